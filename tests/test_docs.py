"""The docs: ``mkdocs build --strict`` passes, README is a front page whose links resolve, and
every tutorial's code runs and prints what the page says it prints.

A tutorial block titled ``run`` (```` ```bash title="run" ```` or ``python``) is executed, in
page order, in a temporary folder that is also ``$ADAPT_HOME`` (a page with the marker
``<!-- docs-test: fresh clone -->`` runs in a ``git clone`` of this checkout instead). A block
titled ``prints`` right after it lists lines the block's output (stdout and stderr) must have,
in order, each a whole line with ``…`` standing for any text.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
README = ROOT / "README.md"
TUTORIALS = DOCS / "tutorials"
CLONE_MARKER = "<!-- docs-test: fresh clone -->"
#: tutorials whose features another change is building (issue 31): their code is not run yet
NOT_RUN_YET: set[str] = set()
#: a block titled by a relative file name is written into the tutorial's folder before its runs
FILE_TITLE = re.compile(r"^[\w.-]+(/[\w.-]+)*\.(py|yaml|yml|txt|toml)$")
FENCE = re.compile(r"^```(\w+)([^\n]*)\n(.*?)^```[ \t]*$", re.M | re.S)
TITLE = re.compile(r'title="([^"]*)"')


@dataclass
class Block:
    language: str
    title: str
    code: str
    line: int


def blocks(page: Path) -> list[Block]:
    text = page.read_text()
    out = []
    for match in FENCE.finditer(text):
        title = TITLE.search(match.group(2))
        out.append(
            Block(
                match.group(1),
                title.group(1) if title else "",
                match.group(3),
                text.count("\n", 0, match.start()) + 1,
            )
        )
    return out


def steps(page: Path) -> list[tuple[Block, Block | None]]:
    """The page's ``run`` blocks, each with the ``prints`` block that follows it (or None)."""
    found = blocks(page)
    out = []
    for i, block in enumerate(found):
        if block.title == "run":
            after = found[i + 1] if i + 1 < len(found) else None
            out.append((block, after if after and after.title == "prints" else None))
        elif block.title == "prints":
            assert i and found[i - 1].title == "run", f"{page.name}:{block.line}: prints of nothing"
    return out


def expect_lines(expected: str, output: str, where: str) -> None:
    """Each line of ``expected`` is a whole line of ``output`` (stripped), in order."""
    lines = [line.strip() for line in output.splitlines()]
    position = 0
    for want in filter(None, (line.strip() for line in expected.splitlines())):
        pattern = re.compile(".*".join(map(re.escape, want.split("…"))))
        for k in range(position, len(lines)):
            if pattern.fullmatch(lines[k]):
                position = k + 1
                break
        else:
            raise AssertionError(f"{where}: no line {want!r} (in order) in the output:\n{output}")


def tutorial_env(home: Path, code_root: Path) -> dict[str, str]:
    """A user's shell: this interpreter's virtualenv first on PATH, ``$ADAPT_HOME`` a fresh
    folder, none of the test session's stores."""
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in {"MLFLOW_TRACKING_URI", "ADAPT_SWEEP_STORAGE", "PYTEST_CURRENT_TEST"}
    }
    env.update(
        ADAPT_HOME=str(home),
        PATH=f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}",
        PYTHONPATH=str(code_root),
        MLFLOW_DISABLE_TELEMETRY="true",
        DVC_NO_ANALYTICS="1",
        PYTHONDONTWRITEBYTECODE="1",
    )
    return env


# --- the site -------------------------------------------------------------------------------


def test_mkdocs_build_strict(tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1", "NO_MKDOCS_2_WARNING": "1"},
    )
    assert done.returncode == 0, done.stderr
    for page in ("index.html", "reference/run/index.html", "tutorials/mlflow/index.html"):
        assert (tmp_path / page).stat().st_size > 1000, page
    # the API reference rendered the docstrings, their Sphinx roles turned into code
    reference = (tmp_path / "reference/core-algorithms/index.html").read_text()
    assert "The interface every agent shares" in reference
    assert ":class:`" not in reference and ":func:`" not in reference


def _nav_pages(nav: list) -> list[str]:
    out = []
    for item in nav:
        if isinstance(item, str):
            out.append(item)
        else:
            for value in item.values():
                out += _nav_pages(value) if isinstance(value, list) else [value]
    return out


def test_every_page_is_in_the_nav_and_every_nav_entry_exists() -> None:
    config = yaml.load((ROOT / "mkdocs.yml").read_text(), Loader=yaml.Loader)
    nav = _nav_pages(config["nav"])
    pages = sorted(str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md"))
    assert sorted(nav) == pages


# --- README, the front page -----------------------------------------------------------------


def _anchor(heading: str) -> str:
    """GitHub's anchor of a Markdown heading."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def test_readme_is_a_front_page_of_at_most_200_lines() -> None:
    text = README.read_text()
    assert len(text.splitlines()) <= 200
    for command in ("make run", "make test", "make mlflow-ui"):
        assert f"{command} " in text, command


def test_readme_table_of_contents_links_every_section_and_resolves() -> None:
    text = README.read_text()
    code_free = re.sub(r"^```.*?^```", "", text, flags=re.M | re.S)
    sections = [_anchor(h) for h in re.findall(r"^## (.+)$", code_free, re.M)]
    contents = re.findall(r"^\d+\. \[[^\]]+\]\(#([^)]+)\)$", text, re.M)
    assert contents == sections, "the contents list every ## section, in order"
    # in the newcomer's order: run, look, sweep, regenerate, extend
    order = ["one-run", "look-at-it-in-mlflow", "one-sweep"]
    order += ["regenerate-the-figures-and-the-report", "extend-it"]
    assert [s for s in contents if s in order] == order


def test_readme_links_point_to_existing_files_and_docs_pages() -> None:
    links = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", README.read_text())
    local = [link for link in links if not link.startswith(("http://", "https://"))]
    assert any(link.startswith("docs/") for link in local)
    missing = [link for link in local if not (ROOT / link).is_file()]
    assert not missing, f"README links to missing files: {missing}"


# --- the tutorials --------------------------------------------------------------------------


def _tutorials() -> list[Path]:
    return sorted(p for p in TUTORIALS.glob("*.md") if p.name != "index.md")


def test_every_tutorial_runs_its_code_except_the_ones_not_built_yet() -> None:
    untested = {p.name for p in _tutorials() if not steps(p)}
    assert untested == NOT_RUN_YET
    for name in NOT_RUN_YET:
        assert "not yet" in (TUTORIALS / name).read_text().lower(), f"{name} says it is untested"


@pytest.mark.slow
def test_the_pipeline_charts_are_what_dvc_dag_draws(tmp_path: Path) -> None:
    """The mermaid charts of the pipeline's pages are ``dvc dag --md --collapse-foreach-matrix``
    of this checkout's dvc.yaml (run in a clone: DVC writes its own files)."""
    clone = tmp_path / "clone"
    subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True, timeout=300)
    for name in ("dvc.yaml", "results/index.yaml"):  # the pipeline as it is now, committed or not
        (clone / name).write_text((ROOT / name).read_text())
    dag = subprocess.run(
        [Path(sys.executable).with_name("dvc"), "dag", "--md", "--collapse-foreach-matrix"],
        cwd=clone,
        capture_output=True,
        text=True,
        check=True,
        timeout=300,
        env=tutorial_env(tmp_path, clone),
    ).stdout
    drawn = dag.split("```mermaid\n", 1)[1].rsplit("```", 1)[0]
    for page in (TUTORIALS / "figures.md", DOCS / "pipeline" / "stages.md"):
        charts = [b.code for b in blocks(page) if b.language == "mermaid"]
        assert charts == [drawn], f"{page.name}: paste dvc dag --md --collapse-foreach-matrix"


def test_expect_lines_matches_whole_lines_in_order() -> None:
    output = "a 1\nrun  x/seed0\nresult 0.99 of 0.99\n"
    expect_lines("run  …/seed0\nresult … of 0.99", output, "here")
    with pytest.raises(AssertionError):
        expect_lines("result …\nrun  …", output, "here")  # out of order
    with pytest.raises(AssertionError):
        expect_lines("run", output, "here")  # a whole line, not a part of one


@pytest.mark.slow
@pytest.mark.parametrize(
    "page", [p for p in _tutorials() if p.name not in NOT_RUN_YET], ids=lambda p: p.stem
)
def test_tutorial(page: Path, tmp_path: Path) -> None:
    home = tmp_path / "home"
    home.mkdir()
    cwd, code_root = home, ROOT
    if CLONE_MARKER in page.read_text():
        cwd = code_root = tmp_path / "clone"
        subprocess.run(["git", "clone", "-q", str(ROOT), str(cwd)], check=True, timeout=300)
    env = tutorial_env(home, code_root)
    for block in blocks(page):
        if FILE_TITLE.match(block.title):
            (cwd / block.title).parent.mkdir(parents=True, exist_ok=True)
            (cwd / block.title).write_text(block.code)
    for block, prints in steps(page):
        where = f"{page.relative_to(ROOT)}:{block.line}"
        command = {"bash": ["bash", "-euo", "pipefail", "-c", block.code]}.get(
            block.language, [sys.executable, "-c", block.code]
        )
        assert block.language in ("bash", "python"), f"{where}: a run block of {block.language}"
        done = subprocess.run(
            command,
            cwd=cwd,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            timeout=900,
        )
        assert done.returncode == 0, f"{where}: exit {done.returncode}\n{done.stdout}"
        if prints:
            expect_lines(prints.code, done.stdout, where)
