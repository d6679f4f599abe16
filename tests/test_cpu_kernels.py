"""The model tests pass whichever CPU kernels torch runs, not only this machine's own.

torch picks its CPU kernels by instruction set when it starts (AVX-512, AVX2, the portable
default; NEON on ARM), and each kernel rounds the sums of a layer in its own order, so float
results of a network differ in their last bits from one CPU to the next. ``ATEN_CPU_CAPABILITY``
forces a lower capability: here the tests that load models and compute Q-values run again, in a
fresh pytest, under ``default`` and ``avx2`` (a capability the CPU lacks is skipped), so one
machine exercises the code paths of several. The normal run of the suite covers the native one.
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: The tests that load saved models and compare their Q-values, actions and results.
MODEL_TESTS = (
    "tests/policies/test_dqn_policy.py",
    "tests/policies/test_dqn_family.py",
    "tests/rl/test_loader.py",
    "tests/rl/test_artifacts.py",
    "tests/rl/test_networks.py",
)
#: x86-64 flags (``/proc/cpuinfo``) each capability needs; torch uses AVX2 only with FMA.
NEEDS = {"default": set(), "avx2": {"avx2", "fma"}}


def _cpu_flags() -> set[str] | None:
    """The CPU's flags from ``/proc/cpuinfo``; None where the file is not there."""
    try:
        text = Path("/proc/cpuinfo").read_text(encoding="utf-8", errors="replace")
    except OSError:
        return None
    for line in text.splitlines():
        key, _, value = line.partition(":")
        if key.strip() in ("flags", "Features"):
            return set(value.split())
    return set()


def _has(capability: str) -> bool:
    if not NEEDS[capability]:
        return True
    if platform.machine().lower() not in ("x86_64", "amd64"):
        return False
    flags = _cpu_flags()
    if flags is None:  # no /proc: ask torch what it runs natively
        import torch

        native = torch.backends.cpu.get_cpu_capability().lower()
        return native in ("avx2", "avx512")
    return NEEDS[capability] <= flags


def test_torch_runs_the_kernels_asked_for() -> None:
    """Inside the runs below: torch took the capability it was asked for (not the native one)."""
    asked = os.environ.get("ATEN_CPU_CAPABILITY")
    if not asked:
        pytest.skip("runs inside test_model_tests_pass_under_other_cpu_kernels")
    import torch

    assert torch.backends.cpu.get_cpu_capability().lower() == asked.lower()


@pytest.mark.slow
@pytest.mark.parametrize("capability", sorted(NEEDS))
def test_model_tests_pass_under_other_cpu_kernels(capability: str) -> None:
    if not _has(capability):
        pytest.skip(f"this CPU has no {capability} kernels")
    env = {**os.environ, "ATEN_CPU_CAPABILITY": capability}
    here = f"{Path(__file__).relative_to(ROOT)}::test_torch_runs_the_kernels_asked_for"
    argv = [sys.executable, "-m", "pytest", "-q", "-m", "not slow", "-p", "no:cacheprovider"]
    proc = subprocess.run(
        [*argv, "-rA", here, *MODEL_TESTS],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
        check=False,
    )
    tail = (proc.stdout + proc.stderr)[-4000:]
    assert proc.returncode == 0, tail
    assert f"PASSED {here}" in proc.stdout, tail  # the kernels asked for were the ones run
