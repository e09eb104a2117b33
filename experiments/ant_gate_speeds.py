"""How far the ants' open-loop push gait moves two_ant_bar_push_v2's gate in 10 s: the pair or
one ant, at full action scale and at the hierarchy's 0.6, with the hinge free or stopped.

Both ants (or ``ant_0`` alone, ``ant_1`` inert) play :data:`coopskill_envs.scripted.ANT_SLED_GAIT`
in its own quarter turn, unsteered, for 200 steps from a start 1.35 m behind the posts (v1's
layout, so that the push starts at once); the table gives the gate's centre travel along the push
direction (+y) and its heading change, each the mean over seeds 0-2, for three slide frictions,
without and with hinge stops at +-0.6 rad (``turn_limit``).

    python experiments/ant_gate_speeds.py

Prints the table and the machine line.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import tyro

from coopskill_envs.core.cli import run_main, usage_errors_on_one_line
from coopskill_envs.scripted import ANT_SLED_GAIT, ANT_SLED_GAIT_TURNS, gait_action
from coopskill_envs.tasks.two_ant_bar_push import TwoAntBarPushEnv
from primitives.precision import machine_line

#: Env steps of each push (10 s), the seeds, the slide friction coefficients and the stops (rad).
STEPS = 200
SEEDS = (0, 1, 2)
FRICTIONS = (0.1, 0.2, 0.3)
STOPS = (None, 0.6)
#: Who pushes, at which action scale.
PUSHERS = (("pair", 1.0), ("pair", 0.6), ("ant_0 alone", 1.0), ("ant_0 alone", 0.6))


def push(env: TwoAntBarPushEnv, who: str, scale: float) -> tuple[float, float]:
    """Mean travel along +y (m) and mean |heading change| (rad) over :data:`SEEDS`."""
    gait = (ANT_SLED_GAIT, ANT_SLED_GAIT_TURNS, False)
    travel, turn = [], []
    for seed in SEEDS:
        env.reset(seed=seed)
        start = env.bar_pose()
        for _ in range(STEPS):
            action = scale * gait_action(gait, env._cycle * env.dt)
            env.step({agent: action if who == "pair" or i == 0 else np.zeros(8)
                      for i, agent in enumerate(env.possible_agents)})
        end = env.bar_pose()
        travel.append(end[1] - start[1])
        turn.append(abs(end[2] - start[2]))
    return float(np.mean(travel)), float(np.mean(turn))


@dataclasses.dataclass
class GateSpeedsConfig:
    """The table has no settings: its pushers, frictions, stops and seeds are the module's constants."""


def main(argv: list[str] | None = None) -> None:
    with usage_errors_on_one_line():
        tyro.cli(GateSpeedsConfig, args=argv, description=__doc__,
                 prog="python experiments/ant_gate_speeds.py")
    print("| bar_friction (slide friction) | hinge stops | "
          + " | ".join(f"{who} x{scale}" for who, scale in PUSHERS) + " |")
    print("|---|---|" + "---|" * len(PUSHERS))
    for friction in FRICTIONS:
        for stop in STOPS:
            env = TwoAntBarPushEnv(terminate_on_success=False, bar_friction=friction, turn_limit=stop,
                                    ant_start_offsets=((-1.25, 1.35), (1.25, 1.35)))
            weight = env.bar.mass * 9.81
            cells = [f"{t:.2f} m, {h:.2f} rad" for t, h in (push(env, w, s) for w, s in PUSHERS)]
            stops = "none" if stop is None else f"+-{stop} rad"
            print(f"| {friction} ({friction * weight:.1f} N) | {stops} | " + " | ".join(cells) + " |",
                  flush=True)
    print(f"machine: {machine_line()}")


if __name__ == "__main__":
    run_main(main)
