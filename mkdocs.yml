# The docs site: `make docs` serves it, `mkdocs build --strict` builds it (tests/test_docs.py).
site_name: adapt
site_description: Reference implementation and reproducibility pipeline of the ADAPT thesis
repo_url: https://github.com/adapt/adapt  # placeholder: the project has no public home yet
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - navigation.top
    - toc.follow
    - content.code.copy
    - search.highlight
nav:
  - Home: index.md
  - Tutorials:
      - tutorials/index.md
      - Review runs and sweeps in MLflow: tutorials/mlflow.md
      - Your own sweep: tutorials/own-sweep.md
      - Regenerate the figures (DVC): tutorials/figures.md
      - Run on several machines: tutorials/several-machines.md
      - Your own env: tutorials/own-env.md
      - Your own agent: tutorials/own-agent.md
  - Guide:
      - One run and its configs: guide/running.md
      - Environments: guide/environments.md
      - Algorithms and protocols: guide/algorithms.md
      - Exploration: guide/exploration.md
      - Evaluation: guide/evaluation.md
      - Tracking (MLflow): guide/tracking.md
      - When things fail: guide/faults.md
      - Sweeps and presets: guide/sweeps.md
      - The sweeper: guide/sweeper.md
      - Parallel and several machines: guide/parallel.md
      - Performance: guide/performance.md
      - Architecture: guide/architecture.md
  - Figures and claims (DVC):
      - pipeline/index.md
      - Stages and the graph: pipeline/stages.md
      - Wall times: pipeline/wall-times.md
      - Where the thesis is silent: pipeline/thesis-gaps.md
  - API reference:
      - reference/index.md
      - adapt.core.envs: reference/core-envs.md
      - adapt.core.algorithms: reference/core-algorithms.md
      - adapt.core.objectives: reference/core-objectives.md
      - adapt.core.evaluation: reference/core-evaluation.md
      - adapt.run: reference/run.md
      - adapt.sweeps: reference/sweeps.md
markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.superfences:
      custom_fences:
        - name: mermaid
          class: mermaid
          format: !!python/name:pymdownx.superfences.fence_code_format
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            filters: ["!^_"]
            heading_level: 2
            extensions:
              - docs/griffe_roles.py
exclude_docs: |
  griffe_roles.py
