"""adapt/cpu_dispatch.py: importing adapt pins numpy's, OpenBLAS' and torch's kernels to AVX2, so
the goldens hold bit for bit on AVX-512 machines too (tests/test_goldens.py is the real check)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from adapt.cpu_dispatch import NATIVE_ENV, PINS, has_avx2, pin

ROOT = Path(__file__).resolve().parents[1]

PROBE = """
import json, adapt, numpy, torch
from numpy._core._multiarray_umath import __cpu_features__ as features
print(json.dumps({"aten": torch.backends.cpu.get_cpu_capability(), "v4": features["X86_V4"]}))
"""


def _probe(**extra: str) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in PINS and k != NATIVE_ENV}
    out = subprocess.run(
        [sys.executable, "-c", PROBE], env=env | extra, cwd=ROOT, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_importing_adapt_first_runs_torch_and_numpy_on_avx2_kernels() -> None:
    probed = _probe()
    if has_avx2():
        assert probed == {"aten": "AVX2", "v4": False}
    else:  # nothing to pin down to: each library keeps its own choice
        assert probed == _probe(**{NATIVE_ENV: "native"})


def test_native_keeps_each_librarys_own_choice() -> None:
    assert pin({NATIVE_ENV: "native"}, modules={}) == {}


def test_pin_sets_only_what_is_unset() -> None:
    environ = {"OPENBLAS_CORETYPE": "Zen"}
    set_now = pin(environ, modules={})
    if has_avx2():
        assert set_now == {k: v for k, v in PINS.items() if k != "OPENBLAS_CORETYPE"}
        assert environ == {**PINS, "OPENBLAS_CORETYPE": "Zen"}
    else:
        assert set_now == {} and environ == {"OPENBLAS_CORETYPE": "Zen"}


def test_a_library_loaded_before_adapt_is_said_in_one_line(
    capsys: pytest.CaptureFixture[str],
) -> None:
    environ: dict[str, str] = {}
    assert pin(environ, modules={"numpy": object()}) == {} and environ == {}
    err = capsys.readouterr().err
    if has_avx2():
        assert err.count("\n") == 1 and "numpy loaded before adapt" in err
        assert "ATEN_CPU_CAPABILITY='avx2'" in err
    else:
        assert err == ""


def test_a_cpu_without_avx2_is_not_pinned(tmp_path: Path) -> None:
    cpuinfo = tmp_path / "cpuinfo"
    cpuinfo.write_text("flags\t\t: fpu sse sse2 avx\n")
    assert not has_avx2(cpuinfo)
    assert not has_avx2(tmp_path / "missing")
