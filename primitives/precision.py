"""Which precision and device the trainers compute in: bf16 on CPUs with matrix units, cuda if lent.

On CPUs with AMX (Intel Sapphire Rapids and later: ``amx_tile``, ``amx_bf16``) a bf16 matmul
runs on the tile units, several times the fp32 rate; ``avx512_bf16`` alone (dot-product
instructions, no tiles: AMD Zen 4, Intel Cooper Lake) helps too: on the 2-core AMD EPYC VM a
256x256x256 bf16 matmul ran at 4.1x the fp32 rate and the hierarchy's fused SAC step at 1.82x
(`benchmarks/trainer_speed.py`, docs/benchmarks.md). Elsewhere bf16 is emulated and slower, so
``auto`` turns it on exactly where :func:`has_bf16_units` says. Both trainers (this package's METRA
trainer and the SAC of `baselines`) use :func:`resolve_bf16` and :func:`resolve_device`, and run
their forward and backward passes under :func:`autocast`: weights, optimiser state and targets
stay fp32, only the matmuls take bf16 inputs.
"""

from __future__ import annotations

import contextlib

import torch

from coopskill_envs.core.machine import cpu_flags
from coopskill_envs.core.machine import machine_line as core_machine_line

#: Values of the ``--bf16`` flag: ``auto`` is on exactly where :func:`has_bf16_units` says so (CPU only).
BF16_MODES = ("auto", "on", "off")
#: Values of the ``--device`` flag: ``auto`` is cuda where torch sees a GPU, else cpu.
DEVICES = ("auto", "cpu", "cuda")


def has_amx() -> bool:
    """Whether this CPU has AMX tiles with bf16 and the OS lets this process use them."""
    probe = getattr(torch.cpu, "_is_amx_tile_supported", None)  # also checks the OS permission
    if probe is not None:
        return bool(probe()) and ("amx_bf16" in cpu_flags() or not cpu_flags())
    return {"amx_tile", "amx_bf16"} <= cpu_flags()


def has_avx512_bf16() -> bool:
    """Whether this CPU has the AVX-512 bf16 dot-product instructions."""
    probe = getattr(torch.cpu, "_is_avx512_bf16_supported", None)
    return bool(probe()) if probe is not None else "avx512_bf16" in cpu_flags()


def has_bf16_units() -> bool:
    """Whether this CPU computes bf16 matmuls natively, faster than fp32: AMX tiles or the
    AVX-512 bf16 dot products (:func:`has_amx`, :func:`has_avx512_bf16`)."""
    return has_amx() or has_avx512_bf16()


def machine_line() -> str:
    """`coopskill_envs.core.machine.machine_line` with the matrix units and torch's kernels."""
    return (f"{core_machine_line()}; AMX {'yes' if has_amx() else 'no'}, avx512_bf16 "
            f"{'yes' if has_avx512_bf16() else 'no'}, torch cpu capability "
            f"{torch.backends.cpu.get_cpu_capability()}")


def resolve_device(device: str) -> torch.device:
    """``"auto"`` -> cuda if torch sees a GPU, else cpu; ``"cpu"``/``"cuda"`` as given.

    Raises:
        ValueError: an unknown name, or ``"cuda"`` where torch sees no GPU.
    """
    if device not in DEVICES:
        raise ValueError(f"device must be one of {list(DEVICES)}, got {device!r}")
    if device == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if device == "cuda" and not torch.cuda.is_available():
        raise ValueError("device 'cuda' asked for, but torch sees no GPU (use 'auto' or 'cpu')")
    return torch.device(device)


def resolve_bf16(mode: str, device: torch.device | str = "cpu") -> bool:
    """Whether to compute in bf16: ``"on"``/``"off"`` as given; ``"auto"`` on a CPU with bf16
    units (AMX or avx512_bf16, :func:`has_bf16_units`).

    On a GPU ``auto`` stays fp32: these networks are too small for its tensor cores to matter.
    ``"on"`` on a CPU without either still runs (emulated, slower than fp32).

    Raises:
        ValueError: a mode not in :data:`BF16_MODES`.
    """
    if mode not in BF16_MODES:
        raise ValueError(f"bf16 must be one of {list(BF16_MODES)}, got {mode!r}")
    if mode == "auto":
        return torch.device(device).type == "cpu" and has_bf16_units()
    return mode == "on"


def autocast(enabled: bool, device: torch.device | str = "cpu") -> contextlib.AbstractContextManager:
    """bf16 autocast for a training step, or nothing.

    Autocast keeps the bf16 copy of each weight it casts until the outermost autocast region
    exits, without noticing in-place updates: a region must not span an optimiser step, or be
    paired with :func:`clear_cast_cache_after` on that optimiser.
    """
    if not enabled:
        return contextlib.nullcontext()
    return torch.autocast(torch.device(device).type, dtype=torch.bfloat16)


def clear_cast_cache_after(optimizer: torch.optim.Optimizer) -> None:
    """Drop autocast's cached bf16 weights after every ``optimizer.step()`` (see :func:`autocast`)."""
    optimizer.register_step_post_hook(lambda *_: torch.clear_autocast_cache())


def output_layer(op, bias: torch.Tensor, x: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
    """``op(bias, x, weight)`` (`torch.addmm`, `torch.baddbmm`, ...), in fp32 even under autocast.

    The output layers' values (Q-values, action means and log-stds) go straight into the losses;
    computing them in fp32 keeps fp32's resolution there at the cost of a matmul that is only
    ``width x outputs`` wide.
    """
    if torch.is_autocast_enabled(x.device.type):
        with torch.autocast(x.device.type, enabled=False):
            return op(bias, x.float(), weight)
    return op(bias, x, weight)
