# Quick start: `make run` and `make test` (set up .venv on first use).
# `make run` installs what running needs (the package and its dependencies); `make test` adds the
# extras of the whole suite (.[dev,cluster]: pytest, ruff, bsuite, the cluster launchers). Each
# install is stamped (.venv/bin/activate, .venv/.extras): after `make run`, `make test` installs
# only the extras; a changed pyproject.toml installs again. pip shows its progress (the first
# install takes minutes: torch, MLflow, DVC); torch stays at the version pyproject.toml pins.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
EXTRAS := $(VENV)/.extras
export MLFLOW_DISABLE_TELEMETRY := true
export DVC_NO_ANALYTICS := 1

.PHONY: run test test-fast lint bench docs dag mlflow-ui dashboard mlflow-server postgres clean-venv

$(BIN)/activate: pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --upgrade pip
	$(BIN)/pip install -e .
	@# a .venv from before issue 36 holds hydra-optuna-sweeper 1.3 (optuna<3): `pip check` fails
	@# and its sampler configs shadow the sweeper's own
	$(BIN)/pip uninstall -y -q hydra-optuna-sweeper 2>/dev/null || true
	touch $(BIN)/activate

$(EXTRAS): $(BIN)/activate
	$(BIN)/pip install -e '.[dev,cluster]'
	touch $(EXTRAS)

run: $(BIN)/activate
	$(BIN)/python -m adapt.train env=deepsea n=10

test: $(EXTRAS)
	$(BIN)/python -m pytest -q

test-fast: $(EXTRAS)
	$(BIN)/python -m pytest -q -m "not slow"

bench: $(EXTRAS)
	$(BIN)/python -m benchmarks

# the docs site (mkdocs.yml, docs/) on http://127.0.0.1:$(DOCS_PORT); tests/test_docs.py builds it
DOCS_PORT ?= 8000
docs: $(EXTRAS)
	$(BIN)/mkdocs serve --dev-addr 127.0.0.1:$(DOCS_PORT)

# the DVC stage graph, one node per stage kind (`dvc dag` of every stage is thousands of columns
# wide); `dvc dag <stage>` shows one stage's ancestors, `dvc dag --md` a mermaid chart
dag: $(BIN)/activate
	$(BIN)/dvc dag --collapse-foreach-matrix

lint: $(EXTRAS)
	$(BIN)/ruff check adapt tests hydra_plugins pipelines benchmarks

# the MLflow UI on the default store (README, "Tracking"): http://127.0.0.1:$(MLFLOW_PORT)
MLFLOW_PORT ?= 5000
mlflow-ui: $(BIN)/activate
	$(BIN)/mlflow ui --backend-store-uri sqlite:///$(or $(ADAPT_HOME),$(CURDIR))/mlflow.db --host 127.0.0.1 --port $(MLFLOW_PORT)

# optuna-dashboard on the sweeps' studies (docs/guide/sweeps.md, "Reviewing a study in
# optuna-dashboard"): http://127.0.0.1:$(DASHBOARD_PORT). The storage is the sweeps' default
# (adapt.sweeps.studies.resolve_storage: $ADAPT_SWEEP_STORAGE, else <home>/optuna.db), or
# STORAGE=<any storage hydra.sweeper.storage takes>; tests/test_dashboard.py runs this target
DASHBOARD_PORT ?= 8080
STORAGE ?=
DASHBOARD_STORAGE = $(BIN)/python -c 'import sys; sys.tracebacklimit = 0; \
	from adapt.sweeps.studies import resolve_storage; print(resolve_storage(sys.argv[1] or None))'
dashboard: $(BIN)/activate
	@storage="$$($(DASHBOARD_STORAGE) '$(STORAGE)')" && \
		exec $(BIN)/optuna-dashboard "$$storage" --host 127.0.0.1 --port $(DASHBOARD_PORT)

# a real tracking server (SQLite backend, or MLFLOW_BACKEND=postgresql://... from `make postgres`,
# + artifact folder under mlflow-server/); then
#   export MLFLOW_TRACKING_URI=http://127.0.0.1:$(MLFLOW_PORT)
MLFLOW_BACKEND ?= sqlite:///$(CURDIR)/mlflow-server/mlflow.db
mlflow-server: $(EXTRAS)
	mkdir -p $(CURDIR)/mlflow-server/artifacts
	$(BIN)/mlflow server --host 127.0.0.1 --port $(MLFLOW_PORT) \
		--backend-store-uri '$(MLFLOW_BACKEND)' \
		--artifacts-destination $(CURDIR)/mlflow-server/artifacts

# a local PostgreSQL (studies, MLflow backend) in postgres/, in the foreground: its socket
# trusts this OS user only, TCP on 127.0.0.1 asks for a password (README, "Several machines")
PG_PORT ?= 5432
postgres: $(EXTRAS)
	$(BIN)/python -m adapt.local_servers postgres --dir $(or $(ADAPT_HOME),$(CURDIR))/postgres --port $(PG_PORT)

clean-venv:
	rm -rf $(VENV)
