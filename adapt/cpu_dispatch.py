"""Pin the numeric libraries' CPU dispatch to AVX2, so that a run gives the same floats bit for bit
on an AVX-512 machine as on the AVX2 machines that recorded the goldens and the results.

NumPy, OpenBLAS and ATen each pick their kernels for the CPU they find at load time, and an
AVX-512 kernel sums in another order than the AVX2 one: the last bit of ``train/objective``
moves (tests/test_goldens.py failed on an AMD EPYC with AVX-512 until these were set). Each
library reads its own documented variable once, when it loads, so :func:`pin` must run before
the first ``import numpy`` or ``import torch``: ``adapt/__init__.py`` calls it, and
``pipelines`` and the tests import ``adapt`` first. A variable already set is left as it is;
``ADAPT_CPU_DISPATCH=native`` keeps every library's own choice (faster, not bit-equal across
machines). On a CPU without AVX2, or not x86-64, nothing is set: there is nothing to pin down to.
CONTRIBUTING.md, "Across machines", says what was checked.
"""

from __future__ import annotations

import os
import platform
import sys
from collections.abc import Mapping, MutableMapping
from pathlib import Path

NATIVE_ENV = "ADAPT_CPU_DISPATCH"
"""``native`` turns the pinning off."""

PINS: dict[str, str] = {
    "ATEN_CPU_CAPABILITY": "avx2",  # torch's ATen kernels
    "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR",  # numpy's dispatched loops
    "OPENBLAS_CORETYPE": "Haswell",  # numpy's and scipy's OpenBLAS
}
"""Each library's variable and the AVX2 value that reproduces the goldens."""

LIBRARIES = ("numpy", "torch", "scipy")


def has_avx2(cpuinfo: Path = Path("/proc/cpuinfo")) -> bool:
    """True on an x86-64 CPU whose flags list ``avx2`` (Linux's ``/proc/cpuinfo``)."""
    if platform.machine().lower() not in ("x86_64", "amd64"):
        return False
    try:
        flags = cpuinfo.read_text()
    except OSError:
        return False
    return " avx2" in flags


def pin(
    environ: MutableMapping[str, str] = os.environ,
    modules: Mapping[str, object] = sys.modules,
) -> dict[str, str]:
    """Set :data:`PINS` in ``environ`` where unset; returns what it set. Nothing when
    ``ADAPT_CPU_DISPATCH=native``, without AVX2, or when one of :data:`LIBRARIES` is already in
    ``modules`` (the variables could no longer take effect: a one-line warning says so)."""
    if environ.get(NATIVE_ENV) == "native" or not has_avx2():
        return {}
    loaded = [name for name in LIBRARIES if name in modules]
    missing = {k: v for k, v in PINS.items() if k not in environ}
    if loaded and missing:
        print(
            f"adapt: {', '.join(loaded)} loaded before adapt, so its CPU dispatch is not pinned "
            "to AVX2 (floats may differ in the last bit from other machines); import adapt "
            "first or set " + " ".join(f"{k}={v!r}" for k, v in missing.items()),
            file=sys.stderr,
        )
        return {}
    environ.update(missing)
    return missing
