"""Record the cross-CPU reference rollouts, and measure the horizon and tolerance of their check.

    MUJOCO_GL=egl python scripts/cross_cpu_tolerance.py measure   # the table of docs/reliability.md
    MUJOCO_GL=egl python scripts/cross_cpu_tolerance.py record --name amd_epyc  # rollouts_amd_epyc.npz
    python scripts/cross_cpu_tolerance.py measure-updates          # the same for the skill updates
    python scripts/cross_cpu_tolerance.py record-updates --name amd_epyc  # skill_updates_amd_epyc.npz

``measure`` compares this machine's seeded rollout of every task (`coopskill_envs.cross_cpu`) with
twins that differ as another CPU would, and with twins whose dynamics differ by 1 %:

* ``numpy baseline ISA``: the same rollout in a child process whose numpy runs its vector loops on
  the x86-64-v2 baseline only (``NPY_DISABLE_CPU_FEATURES``), the SIMD-path change that another
  CPU makes;
* ``libm without FMA``: the same in a child process whose glibc picks the math functions' variants
  for a CPU without FMA and AVX (``GLIBC_TUNABLES=glibc.cpu.hwcaps=...``): MuJoCo's ``sin``,
  ``cos``, ``exp`` and ``sqrt`` calls then round differently in their last bits;
* ``qpos + 1e-14``: every coordinate of the start shifted by 1e-14 (a few last bits);
* ``bar mass``, ``bar friction``, ``ant_0 gear``, ``ant_0 torso mass`` and the others of
  ``cross_cpu.dynamics_changes`` (the push rollouts': the gate's mass and frictions, each robot's
  gear): one parameter times 1.01.

``measure-updates`` does the same for six skill updates of each objective (`primitives.cross_cpu`,
fp32, one thread): twins whose torch runs its AVX2 kernels or its unvectorised ones
(``ATEN_CPU_CAPABILITY``), and one whose learning rate is 1 % higher; it prints the largest
``|a - b| / (1 + |b|)`` of the stats and parameters, against ``UPDATE_RTOL``.

It prints the largest absolute difference of observations and rewards within the first H steps,
for several H, and the machine it ran on. The check's :data:`HORIZON` and :data:`ATOL`
(`coopskill_envs.cross_cpu`) must sit between the two groups.
"""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Literal

import numpy as np

from coopskill_envs import cross_cpu
from coopskill_envs.core.cli import check_retired_flags, run_main, usage_errors_on_one_line
from coopskill_envs.core.files import atomic_path
from coopskill_envs.core.machine import machine_line

#: Where the tests read the recorded arrays (``tests/cross_cpu_references.py``).
DATA = Path(__file__).resolve().parent.parent / "tests" / "data"

HORIZONS = (10, 25, 50, 75, 100, 150, 200, 300)
#: numpy's run-time dispatched instruction sets on x86-64; disabling them leaves the baseline.
_NUMPY_DISPATCH = "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"
#: glibc's hardware capabilities to mask (glibc >= 2.26 names), as on a CPU without FMA or AVX.
_GLIBC_NO_FMA = "glibc.cpu.hwcaps=-AVX2,-FMA,-AVX512F,-AVX,-FMA4"


def current_tasks() -> list[str]:
    """Every current task's rollout case, and each bar task's push case (``"<task> push"``)."""
    import coopskill_envs

    return sorted([*coopskill_envs.list_envs(),
                   *(cross_cpu.case_name(task, push=True) for task in cross_cpu.push_tasks())])


def _recorded_in_child(command: list[str], environment: dict) -> dict[str, dict[str, np.ndarray]]:
    """This script's ``record`` or ``record-updates`` run in a child process with ``environment``
    added (a twin that takes another CPU's code paths), its arrays split by task or objective."""
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "recorded.npz"
        subprocess.run([sys.executable, __file__, *command, "--output-file", str(out)],
                       env={**os.environ, **environment}, check=True, stdout=subprocess.DEVNULL)
        with np.load(out) as data:
            return _split(dict(data))


def _split(arrays: dict[str, np.ndarray]) -> dict[str, dict[str, np.ndarray]]:
    """``{"group/field": array}`` -> ``{group: {field: array}}`` (a group: a task or an objective)."""
    groups: dict[str, dict[str, np.ndarray]] = {}
    for key, value in arrays.items():
        group, _, field = key.partition("/")
        groups.setdefault(group, {})[field] = value
    return groups


def measure(tasks: list[str]) -> None:
    print(f"machine: {machine_line()}")
    print("largest |difference| of observations and rewards within the first H steps of the seeded "
          f"rollout (seed {cross_cpu.SEED}); check: H = {cross_cpu.HORIZON}, tolerance {cross_cpu.ATOL:g}")
    children = {
        "numpy baseline ISA": _recorded_in_child(["record", "--tasks", *tasks],
                                                 {"NPY_DISABLE_CPU_FEATURES": _NUMPY_DISPATCH}),
        "libm without FMA": _recorded_in_child(["record", "--tasks", *tasks],
                                               {"GLIBC_TUNABLES": _GLIBC_NO_FMA}),
    }
    print("| task | twin | " + " | ".join(f"H={h}" for h in HORIZONS) + " |")
    print("|---|---|" + "---:|" * len(HORIZONS))
    for task in tasks:
        # The children record each case's own length (a push rollout is shorter than H = 300).
        steps = cross_cpu.case_steps(task)
        horizons = [horizon for horizon in HORIZONS if horizon <= steps]
        base = cross_cpu.task_rollout(task, steps=steps)
        twins = {name: rollouts[task] for name, rollouts in children.items()}
        twins.update({name: cross_cpu.task_rollout(task, steps=steps, perturb=perturb)
                      for name, perturb in cross_cpu.perturbations(task).items()})
        for name, twin in twins.items():
            gaps = [f"{cross_cpu.deviation(twin, base, horizon):.1e}" for horizon in horizons]
            gaps += ["-"] * (len(HORIZONS) - len(horizons))
            print(f"| {task} | {name} | " + " | ".join(gaps) + " |", flush=True)


def _updates(overrides: dict | None = None) -> dict[str, np.ndarray]:
    import torch

    from primitives.config import ALGOS
    from primitives.cross_cpu import update_arrays

    torch.set_num_threads(1)
    arrays = {}
    for algo in ALGOS:
        for key, value in update_arrays(algo, **(overrides or {})).items():
            arrays[f"{algo}/{key}"] = value
    return arrays


def measure_updates() -> None:
    from primitives.config import ALGOS, TrainConfig
    from primitives.cross_cpu import UPDATE_RTOL, update_deviation

    print(f"machine: {machine_line()}")
    print(f"largest |a - b| / (1 + |b|) after six skill updates; check: tolerance {UPDATE_RTOL:g}")
    base = _split(_updates())
    twins = {f"torch {cap} kernels": _recorded_in_child(["record-updates"], {"ATEN_CPU_CAPABILITY": cap})
             for cap in ("avx2", "default")}
    twins["learning rate x1.01"] = _split(_updates({"learning_rate": TrainConfig.learning_rate * 1.01}))
    print("| objective | twin | stats and parameters |")
    print("|---|---|---:|")
    for algo in ALGOS:
        ours = base[algo]
        for name, twin in twins.items():
            theirs = twin[algo]
            print(f"| {algo} | {name} | {update_deviation(theirs, ours):.1e} |")


def _write_npz(arrays: dict[str, np.ndarray], out: Path) -> None:
    with atomic_path(out) as temp, open(temp, "wb") as f:
        np.savez_compressed(f, **arrays)


def record(tasks: list[str], out: Path) -> None:
    arrays = {}
    for task in tasks:
        for field, value in cross_cpu.task_rollout(task, steps=cross_cpu.case_steps(task)).items():
            arrays[f"{task}/{field}"] = value
    _write_npz(arrays, out)
    print(f"wrote {out} ({', '.join(tasks)}) on {machine_line()}")


@dataclasses.dataclass
class ToleranceConfig:
    """What to measure or record."""

    command: Literal["measure", "record", "measure-updates", "record-updates"]
    """measure: the rollouts' twins table; record: this machine's reference rollouts;
    measure-updates, record-updates: the same for the skill updates"""
    tasks: list[str] | None = None
    """rollout cases: task names, or "<task> push" for a bar task's scripted pair push; None: every
    current task and push (measure, record)"""
    name: str | None = None
    """record, record-updates: the machine's short name, e.g. amd_epyc"""
    output_file: Path | None = None
    """record, record-updates: the file to write; None: tests/data/rollouts_NAME.npz
    (skill_updates_NAME.npz)"""

    def __post_init__(self) -> None:
        if self.command.startswith("record") and self.output_file is None and not self.name:
            raise ValueError(f"{self.command} needs --name or --output-file, got neither")


def main(argv: list[str] | None = None) -> int:
    import tyro

    argv = check_retired_flags(sys.argv[1:] if argv is None else argv, {"--out": "--output-file"})
    with usage_errors_on_one_line():
        args = tyro.cli(ToleranceConfig, args=argv, description=__doc__,
                        prog="python scripts/cross_cpu_tolerance.py",
                        config=(tyro.conf.PositionalRequiredArgs,))
    if args.command == "measure":
        measure(args.tasks or current_tasks())
        return 0
    if args.command == "measure-updates":
        measure_updates()
        return 0
    if args.command == "record-updates":
        out = args.output_file or DATA / f"skill_updates_{args.name}.npz"
        _write_npz(_updates(), out)
        print(f"wrote {out} on {machine_line()}")
        return 0
    record(args.tasks or current_tasks(), args.output_file or DATA / f"rollouts_{args.name}.npz")
    return 0


if __name__ == "__main__":
    run_main(main)
