"""Frames per second of ``env.render()`` with the ``default`` and ``fast`` render presets.

For each task, in the same process and interleaved in repeats, two envs (one per preset) at the
same size render after every env step of the same seeded random actions; only ``render()`` is
timed. Prints the median fps of each preset and their ratio (fast / default), with the OpenGL
renderer that did the work (``llvmpipe`` is Mesa's software rasteriser).

    MUJOCO_GL=egl python benchmarks/render_speed.py [--width 480] [--height 480] [--frames 20] [--repeats 3]

``fast`` switches off MuJoCo's shadow map (4096x4096 by default), the reflection pass and
multisampling; see `MultiRobotEnv.render_preset`.
"""

from __future__ import annotations

import dataclasses
import os
import statistics
import sys
import time

import numpy as np
import tyro

import coopskill_envs
from coopskill_envs.core.cli import check_retired_flags, run_main, usage_errors_on_one_line
from coopskill_envs.core.machine import machine_line
from coopskill_envs.core.multi_robot_env import RENDER_PRESETS


def gl_renderer() -> str:
    """The current OpenGL context's renderer string, or why it could not be read."""
    try:
        from OpenGL import GL

        return GL.glGetString(GL.GL_RENDERER).decode()
    except Exception as error:  # PyOpenGL missing, or no current context
        return f"unknown ({type(error).__name__})"


def time_render(env, actions: list[dict]) -> float:
    elapsed = 0.0
    for step_actions in actions:
        env.step(step_actions)
        if not env.agents:
            env.reset()
        start = time.perf_counter()
        env.render()
        elapsed += time.perf_counter() - start
    return len(actions) / elapsed


def bench_task(name: str, *, width: int, height: int, frames: int, rounds: int) -> tuple[dict, str]:
    module = coopskill_envs.load_env_module(name)
    envs = {}
    for preset in RENDER_PRESETS:
        env = module.parallel_env(render_mode="rgb_array", width=width, height=height, max_cycles=10**6)
        env.render_preset = preset
        env.reset(seed=0)
        env.render()  # make the GL context and upload the model before timing
        envs[preset] = env
    renderer = gl_renderer()
    rng = np.random.default_rng(0)
    spaces = {a: envs["default"].action_space(a) for a in envs["default"].possible_agents}
    actions = [{a: rng.uniform(s.low, s.high).astype(s.dtype) for a, s in spaces.items()}
               for _ in range(frames)]
    rates = {preset: [] for preset in RENDER_PRESETS}
    for _ in range(rounds):
        for preset, env in envs.items():
            rates[preset].append(time_render(env, actions))
    for env in envs.values():
        env.close()
    return {preset: statistics.median(values) for preset, values in rates.items()}, renderer


@dataclasses.dataclass
class RenderConfig:
    """What to render, and how often."""

    width: int = 480
    """frame width, pixels"""
    height: int = 480
    """frame height, pixels"""
    frames: int = 20
    """frames per preset per repeat"""
    repeats: int = 3
    """interleaved repeats of each measurement; medians are reported"""
    tasks: list[str] = dataclasses.field(default_factory=coopskill_envs.list_envs)
    """tasks to measure; the default: every registered task"""

    def __post_init__(self) -> None:
        for task in self.tasks:
            coopskill_envs.check_env_name(task)
        for flag, value in (("--width", self.width), ("--height", self.height), ("--frames", self.frames),
                            ("--repeats", self.repeats)):
            if value < 1:
                raise ValueError(f"{flag} must be >= 1, got {value}")


def main(argv: list[str] | None = None) -> None:
    argv = check_retired_flags(sys.argv[1:] if argv is None else argv)
    with usage_errors_on_one_line():
        args = tyro.cli(RenderConfig, args=argv, description=__doc__,
                        prog="python benchmarks/render_speed.py")

    print(
        f"machine: {machine_line()}; MUJOCO_GL={os.environ.get('MUJOCO_GL', '(unset)')}; "
        f"{args.width}x{args.height}, frames/repeat={args.frames} repeats={args.repeats} (medians)"
    )
    print("load average (1, 5, 15 min) before: " + ", ".join(f"{x:.2f}" for x in os.getloadavg()))
    rows = [(name, *bench_task(name, width=args.width, height=args.height, frames=args.frames,
                               rounds=args.repeats))
            for name in args.tasks]
    print("load average (1, 5, 15 min) after: " + ", ".join(f"{x:.2f}" for x in os.getloadavg()))
    print(f"OpenGL renderer: {rows[0][2]}")
    print("| task | default fps | fast fps | ratio fast/default |")
    print("|---|---:|---:|---:|")
    for name, rates, _ in rows:
        ratio = rates["fast"] / rates["default"]
        print(f"| {name} | {rates['default']:.1f} | {rates['fast']:.1f} | {ratio:.1f} |")


if __name__ == "__main__":
    run_main(main)
