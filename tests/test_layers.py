"""The package's layers (README, "Architecture"): who may import whom, read from the code."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ORCHESTRATION = (
    "adapt.run",
    "adapt.sweeps",
    "adapt.train",
    "adapt.local_servers",
    "hydra_plugins",
    "pipelines",
    "mlflow",
    "optuna",
)
#: layer folder → the imports it must not make
FORBIDDEN = {
    "adapt/core": ORCHESTRATION,
    "adapt/run": ("adapt.sweeps", "adapt.local_servers", "hydra_plugins", "pipelines", "optuna"),
    "adapt/sweeps": ("adapt.local_servers", "hydra_plugins", "pipelines"),
    "adapt/core/features": (
        "adapt.core.objectives",
        "adapt.core.exploration",
        "adapt.core.algorithms",
    ),
}


def imports(path: Path) -> set[str]:
    """Every absolute module a file imports (at any depth of the file)."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names.update(f"{node.module}.{a.name}" for a in node.names)
    return names


@pytest.mark.parametrize("layer", sorted(FORBIDDEN))
def test_a_layer_imports_nothing_above_it(layer: str) -> None:
    files = sorted((ROOT / layer).rglob("*.py"))
    assert files, layer
    for path in files:
        bad = {n for n in imports(path) if n.startswith(FORBIDDEN[layer])}
        assert not bad, f"{path.relative_to(ROOT)} imports {sorted(bad)}"


def test_the_package_has_no_flat_modules_but_its_entry_points() -> None:
    """The layers are folders; at the top only the package's entry points, its servers, the
    results version and the CPU pins (which ``adapt/__init__.py`` sets before any layer loads
    numpy or torch)."""
    flat = {p.name for p in (ROOT / "adapt").glob("*.py")}
    entry_points = {"train.py", "sync.py", "api.py"}
    allowed = {"__init__.py", "local_servers.py", "version.py", "cpu_dispatch.py", *entry_points}
    assert flat <= allowed, flat
