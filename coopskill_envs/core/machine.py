"""Which machine this is: the facts that decide a run's bits and speed, for logs and benchmarks.

Floats differ between CPUs in their last bits (glibc picks its math functions' variants, numpy
and torch their vector code, by the CPU's features), so every benchmark and recorded figure names
its machine with :func:`machine_line`, and the tests' exact pins are keyed to
:func:`platform_fingerprint` (``tests/pins.py``). Nothing here imports torch; the trainers' own
line (`primitives.precision.machine_line`) adds its matrix units and kernels.
"""

from __future__ import annotations

import functools
import importlib.metadata
import os
import platform

#: The CPU flags that change which vector code numpy, MuJoCo's libm calls and torch run.
ISA_FLAGS = ("avx2", "avx512f", "avx512_bf16", "avx512fp16", "amx_tile")


@functools.cache
def _cpuinfo() -> dict[str, str]:
    """The first processor's fields of /proc/cpuinfo (empty where there is none, e.g. macOS)."""
    fields: dict[str, str] = {}
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if not line.strip():
                    break
                key, _, value = line.partition(":")
                fields.setdefault(key.strip(), value.strip())
    except OSError:
        pass
    return fields


def cpu_flags() -> frozenset[str]:
    """The CPU's feature flags (empty where /proc/cpuinfo is not there)."""
    return frozenset(_cpuinfo().get("flags", "").split())


def cpu_model() -> str:
    """The CPU's model name."""
    return _cpuinfo().get("model name") or platform.processor() or platform.machine()


def isa() -> list[str]:
    """The flags of :data:`ISA_FLAGS` this CPU has, in that order."""
    flags = cpu_flags()
    return [flag for flag in ISA_FLAGS if flag in flags]


def cores_usable() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def _version(package: str) -> str | None:
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return None


@functools.cache
def platform_fingerprint() -> dict[str, object]:
    """CPU, instruction sets and library versions: where two of these differ, so may the bits."""
    import mujoco
    import numpy as np

    return {
        "machine": platform.machine(),
        "cpu": cpu_model(),
        "isa": isa(),
        "python": ".".join(platform.python_version_tuple()[:2]),
        "mujoco": mujoco.__version__,
        "numpy": np.__version__,
        "torch": _version("torch"),
    }


def machine_line() -> str:
    """One line naming this machine: CPU, usable cores, instruction sets, library versions."""
    fp = platform_fingerprint()
    return (f"{fp['cpu']} ({fp['machine']}, {cores_usable()} cores usable; "
            f"{' '.join(fp['isa']) or 'no AVX2'}), python {fp['python']}, mujoco {fp['mujoco']}, "
            f"numpy {fp['numpy']}, torch {fp['torch'] or 'not installed'}")
