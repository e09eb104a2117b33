"""Two ants, one light gate on a turning sled: push it to a goal pose that turns it, and leave it at
rest there.

![two_ant_bar_push_v2](../images/two_ant_bar_push.png)

A random-action rollout (`python -m coopskill_envs.play --task two_ant_bar_push_v2 --policy random --strip docs/images/two_ant_bar_push_strip.png`):

![two_ant_bar_push_v2 rollout](../images/two_ant_bar_push_strip.png)

*Left: the start, the gate (orange) and its goal pose (green). Right: the goal reached by the two
ants' planner at the hierarchy's action scale 0.6, each ant through its own actuators
(`experiments/bar_push_calibration.py images`).*

## Description
Two Gymnasium ants stand behind a 3 m **gate** lying on an open floor: a 0.2 m post at each end and
a beam between their tops whose underside is 1.1 m up, above a walking ant's torso, so that an ant
walks under the beam and the posts are the gate's only pushing surfaces (`span_clearance`). The
posts' inner faces stand 2.6 m apart, farther than an ant's 2.26 m from foot to foot, so that an
ant between them cannot strike both (`post_length`). The
gate is a light sled (3 kg): it slides on the floor's x and y (two slide joints, each with the dry
friction `bar_friction * bar_mass * g`, 5.9 N) and **turns** about its centre on a hinge (dry
friction `turn_friction`, 0.5 N m) with a small moment of inertia (`yaw_inertia` 0.3 kg m^2; a
uniform 3 kg gate's would be 3.9). Each episode samples a goal pose ahead of the gate that turns
it by 0.3 to 0.6 rad either way (`goal_heading_change`), each end advancing along the push
direction by 0.8 to 3.0 m (`goal_end_advance`), the two ends by amounts that differ by
`bar_length * sin(turn)` (`coopskill_envs.tasks.bar.TurnGoals`, drawn area-uniformly over those
pairs of advances: the goal centre lies 1.25 to 2.55 m ahead). The team succeeds when the gate's
centre is within `position_tolerance` of the goal centre, its heading within `heading_tolerance`
of the goal heading (modulo pi), **and the gate is at rest**: its centre slower than `rest_speed`
and its yaw rate under `rest_yaw_rate` in magnitude (`coopskill_envs.tasks.bar.RestRule`,
ManiSkill's `is_static`). A gate pushed through the goal pose does not succeed; one that stops on
it does. The reward is sparse and shared.

Why one ant is not enough, measured (tables below): a push at one post turns the gate about its
centre and moves the centre little (the hinge gives way long before the slides do: 0.5 N m at
1.4 m is 0.36 N at a post, against 5.9 N of slide friction), so a lone ant that pushes one post, the
other, or both in turn swings the gate about; pushes at both posts at once slide it. A lone ant
that works from the centre, under the beam, can reach one post at a time (`tests/test_bar_push.py`
checks the spacing against an ant's reach): with v2's first posts,
0.5 m long and 2.0 m apart, its feet struck both and it reached 2 of 20 goals; with these, none
(0 of 20 for each of six lone strategies, at three times the pair's search). Why a policy
that looks at nothing does not win it, measured (`experiments/bar_floors.py`): the goals spread
over 0.6 rad of turn, either way, and 2.2 m of advance for each end, against 0.3 m and 0.1 rad of
tolerance, so no fixed push lands many of them, and a gate still being pushed is not at rest.

## Agents
`ant_0` (behind the gate's local -x post) and `ant_1` (behind its +x post), both present until the
episode ends.

## Action space
`Box(-1, 1, (8,), float32)` per agent: the torques of `Ant-v5`, as in `two_ant_reach_v0`. Finite
values outside `[-1, 1]` are clipped. An action may be a numpy array, a list or a torch tensor
(taken as its values: detached, on the CPU, bfloat16 as float32). A missing or unknown agent key,
a string, `None`, a mapping, a ragged nesting of lists, a wrong shape, a dtype that is not a real
number type, or a NaN/inf raises `coopskill_envs.core.ActionError` (a `ValueError`) naming the
agent, and the simulation is left as it was.

## Observation space
`Box(-inf, inf, (44,), float64)` per agent, world frame; "own" is the observing ant's torso x-y.
The layout is v1's; "bar" is the gate.

| index | quantity | unit |
|---|---|---|
| 0-26 | own proprioception, the layout of `coopskill_envs.robots.ant` | m, rad, m/s, rad/s |
| 27-28 | gate centre minus own x-y | m |
| 29-30 | gate heading as (cos 2h, sin 2h) | |
| 31-32 | gate's local -x end minus own x-y | m |
| 33-34 | gate's local +x end minus own x-y | m |
| 35-36 | goal centre minus own x-y | m |
| 37-38 | goal heading as (cos 2h, sin 2h) | |
| 39-40 | gate centre x-y velocity | m/s |
| 41 | gate yaw rate | rad/s |
| 42-43 | teammate torso x-y minus own x-y | m |

`state()`: `Box(-inf, inf, (68,), float64)`: `qpos` (33: the gate's x and y slides, its
displacement from the origin, and its hinge angle from the start heading, then `ant_0`'s free
joint and 8 hinges, then `ant_1`'s), `qvel` (31, same order), then the goal pose view (4:
`(x, y, cos 2h, sin 2h)`).

## Goal view (for HER)
* `achieved_goal()`: `(7,)` = the gate's centre x-y and `(cos 2h, sin 2h)` of its heading h, then
  its centre's x-y velocity (m/s) and its yaw rate (rad/s).
* `desired_goal()`: `(7,)` = the goal pose's `(x, y, cos 2h, sin 2h)`, then zeros.
* The doubled angle is the same for h and h + pi and continuous in h, so relabelled goals have no
  seam at +-pi/2 (`coopskill_envs.tasks.bar`).
* `compute_reward(achieved, desired, info)` takes any leading batch shape and returns 1.0 where
  the centres are within `position_tolerance`, the heading error (half the angle between the
  doubled-angle vectors, in [0, pi/2]) is within `heading_tolerance` and the achieved velocities
  are at rest, else 0.0; it is exactly the reward the env returns. It ignores the desired view's
  velocity entries, so a relabelled goal still asks for rest.

## Rewards
1.0 for both agents on every step at which the success condition holds, else 0.0.

## Starting state
The gate lies at `(0, 0)` with heading 0 (long axis along world x), plus uniform noise of
`bar_start_noise` (m, rad). `ant_i` stands at `ant_start_offsets[i]` (along the gate, behind it)
facing it, with `Ant-v5`'s reset noise: by default behind each post's centre (1.4 m either side of
the gate's centre), 2.4 m behind the gate's centre line (far enough that a post the other ant turns back does not reach an ant standing still;
at v1's 1.35 m it did, and a lone ant then walked the gate about the idle ant as a pivot). The goal
lies ahead of the gate (its +y side, away from the ants), along the chord of its turn.
`reset(options={"goal": (x, y, heading)})` fixes the goal pose and
`reset(options={"bar": (x, y, heading)})` the start pose.

## Reset options
`reset(seed=None, options=None)`: `seed` is `None` or an int >= 0; `options` is `None` or a
mapping whose keys are among the ones below. An unknown key (a typo such as `goals` for
`goal`) raises `coopskill_envs.core.ResetOptionError` listing the known keys; until 2026-12-25
(issue 38) it was ignored, Gymnasium's convention, so a typo silently drew a random goal. PettingZoo's API tests'
probe, `options={"options": 1}`, is accepted and ignored.

| key | value |
|---|---|
| `bar` | the gate's start pose `(x, y, heading)`, real numbers (a list, tuple or array; torch tensors too), metres and radians, with `abs(heading) <= 2 pi` and the whole gate (all four corners of its footprint) within the farthest goal centre (`goal_end_advance[1] / cos(goal_heading_change[1] / 2)`) + sqrt 2 `bar_start_noise[0]` + the gate's half diagonal of the origin (4.79 m at the defaults: every pose the task draws lies there), and at least 0.8 m (a leg's reach along x or y) from each ant's start x-y. The start noise is then not applied. |
| `goal` | the goal pose `(x, y, heading)`, the same rules. A goal that the start already reaches is refused: its centre within `position_tolerance` and its heading within `heading_tolerance` (modulo pi) of the start pose, each widened by the start noise when `bar` is not given (`bar_start_noise`, sqrt 2 times its x-y part). |

Everything is checked before anything changes. A refused reset raises
`coopskill_envs.core.ResetError` (a `ValueError`; `ResetTypeError`, also a `TypeError`, for a
value of the wrong type, e.g. a string pose or an `options` that is not a mapping) naming the
argument or key, what was expected and what came; the env, its random generator (a refused
reset with a seed does not reseed) and the running episode are then exactly as before, and
`step` carries on with that episode.

## Episode end
* Terminated when the success condition holds (at rest on the goal) and `terminate_on_success` is
  true.
* Truncated after `max_cycles` steps, or at once if the physics becomes unstable; then
  `info[agent]["physics_unstable"]` is true.
* A flipped ant does not end the episode (`info[agent]["flipped"]` shows it).

Evaluations report the **success once** (at some step: where the episode ends by default) beside
the **success at the end** (at the last step, with `terminate_on_success=False`), as ManiSkill
does (`baselines.run.evaluation`).

## Info
Every `info[agent]` holds `is_success`, `bar_distance` (m), `heading_error` (rad, modulo pi, in
[0, pi/2]), `contact_impulse` (this ant's contact impulse on the gate since reset, N s, summed over
every physics step), `contact_impulse_share` (its fraction of the team's; 0 before any contact),
`contact_impulse_shares` (every ant's share, in agent order), `flipped`, `torso_xy`, `physics_unstable` and `cycle`.

## Measurements behind the defaults
Every figure below on the 20 evaluation seeds (`baselines.run.evaluation.eval_seeds(20)`,
1000000-1000019) unless a row says fewer, the task run with termination off so that one episode
gives "once" (success at some step, where the episode ends by default) and "at the end" (at its
last step). Machine: AMD EPYC, 2 cores usable (shared by two such runs), AMX no, Python 3.11,
MuJoCo 4.2.0, numpy 2.4.6, torch 2.13.0+cpu, 2026-12-24, at the commit that gave the gate its
0.2 m posts. How the defaults were reached, with every screen run on the way: docs/history.md
("two_ant_bar_push_v2: from the gate candidate to the task", then "two_ant_bar_push_v2: posts
that a lone ant cannot reach both of").

**Planners** (`experiments/bar_planner.py`, `coopskill_envs.scripted.ant_push_planner`): a
`PushPlanner` over *gait macros* of 10 steps, each candidate simulated on a scratch copy of the
env's `MjData`, the best executed on the real env, then it plans again; the ants act only through
their own actuators (nothing writes forces or the gate's state), and a lone ant's partner is
inert (zero action). Score: the gate's two ends' distances to the goal's ends, plus 0.3 per metre
of each pushing ant's distance to its spot behind its post. A macro stops at a success step, and
the planner then holds. Two ants: each plays `ANT_GATE_GAIT` (searched on this gate at the
hierarchy's action scale 0.6, `python experiments/bar_push_calibration.py ant-gate --search`) in
8 ways (as it is or mirrored, in each of its 4 quarter turns), or the slow `ANT_SLED_GAIT`
straight ahead (as it is or mirrored), or stands still: 11 x 11 = 121 macros per choice. A lone
ant: every searched gait (`ANT_LONE_SLED_GAIT`, `ANT_SLED_GAIT`, `ANT_GATE_GAIT`), each also
steered by a hip offset of 0.4, in 8 ways, played at 0.6 and at 1.0 of its actions
(`--amplitudes 0.6 1.0`), with `--beam 1` (every first macro's best continuation searched too):
194 macros per choice, pushing at its post's centre, at the gate's centre (under the beam), or
at each post in turn for 100 steps (`--spot end0|end1|centre|walk`). "budget": env steps
simulated per episode; every lone ant's is about 3 times the pair's.

| planner | command | once | at the end | final distance / heading error (median) | contact shares | budget per episode | wall |
|---|---|---:|---:|---:|---:|---:|---:|
| both ants, every action x 0.6 (the hierarchy's ant scale) | `python experiments/bar_planner.py --task two_ant_bar_push_v2 --robots both --action-scale 0.6`, as `--episodes 6` and `--episodes 20 --skip 6` | **0.95** (19/20) | **0.95** (19/20) | 0.259 m / 0.051 rad | 0.50 / 0.50 | 41,424 | 338 s |
| both ants, full scale, every gait at 0.6 and 1.0 of its actions (241 macros per choice), 6 episodes | `python experiments/bar_planner.py --task two_ant_bar_push_v2 --robots both --amplitudes 0.6 1.0 --episodes 6` | 0.17 (1/6) | 0.17 (1/6) | 0.599 m / 0.155 rad | 0.55 / 0.45 | 152,016 | 500 s |
| `ant_0` alone, walking (each post in turn, 100 steps) | `python experiments/bar_planner.py --task two_ant_bar_push_v2 --robots 0 --spot walk --amplitudes 0.6 1.0` | **0.00** (0/20) | **0.00** (0/20) | 1.668 m / 0.488 rad (closest 0.529 m) | 1.00 / 0.00 | 126,576 (3.1x the pair's) | 1,174 s |
| `ant_1` alone, walking | `... --robots 1 --spot walk --amplitudes 0.6 1.0` | **0.00** (0/20) | **0.00** (0/20) | 1.559 m / 0.321 rad (closest 1.088 m) | 0.01 / 0.99 | 125,020 (3.0x) | 1,140 s |
| `ant_0` alone, at the centre (under the beam) | `... --robots 0 --spot centre --amplitudes 0.6 1.0` | **0.00** (0/20) | **0.00** (0/20) | 1.687 m / 0.240 rad (closest 1.396 m) | 1.00 / 0.00 | 123,414 (3.0x) | 1,130 s |
| `ant_1` alone, at the centre | `... --robots 1 --spot centre --amplitudes 0.6 1.0` | **0.00** (0/20) | **0.00** (0/20) | 1.708 m / 0.260 rad (closest: 1000019, 0.272 m and 0.114 rad) | 0.01 / 0.99 | 128,034 (3.1x) | 1,150 s |
| `ant_0` alone, at its post | `... --robots 0 --spot end0 --amplitudes 0.6 1.0` | **0.00** (0/20) | **0.00** (0/20) | 1.710 m / 0.528 rad (closest 1.096 m) | 1.00 / 0.00 | 126,478 (3.1x) | 1,146 s |
| `ant_1` alone, at its post | `... --robots 1 --spot end1 --amplitudes 0.6 1.0` | **0.00** (0/20) | **0.00** (0/20) | 1.667 m / 0.629 rad (closest 0.756 m) | 0.00 / 1.00 | 125,408 (3.0x) | 1,337 s |

The pair at x 0.6 first succeeds at step 169-479 (median 309); its one failure (1000015) ends
0.68 m and 0.19 rad off. No lone ant succeeded in any of its 120 planned episodes (six
strategies, 20 each); the nearest, `ant_1` at the centre on 1000019, ended inside the position
tolerance but 0.114 rad off the goal heading (tolerance 0.1). With v2's first posts (0.5 m long,
their inner faces 2.0 m apart, within an ant's reach of both) `ant_0` at the centre succeeded in
2 of 20 (docs/history.md, "how a lone ant at the centre succeeds"): its feet struck both posts'
inner faces and the light gate advanced in bursts. At full action scale (its macros a superset of
the x 0.6 pair's) the pair reached 1 of the first 6 goals, its failures 0.33-1.66 m off: the gate
gait is searched at x 0.6, and the one-macro-ahead search, given the full-scale pushes too, ends
worse (why was not looked into; with the first posts and their gait the full-scale pair reached
0.90). The task's two-robot reference is the pair at x 0.6.

**Floors** (`python experiments/bar_floors.py --task two_ant_bar_push_v2 --verbose`): policies
that look at nothing. "moved": the fraction of episodes whose gate ends >= 0.1 m or >= 0.1 rad
from its start. Constant actions: every joint, the hips alone or the ankles alone at -1, -0.5,
0.5 or 1, for both ants and for `ant_0` alone (the ants are mirror images about the gate's normal;
24 policies: none reaches the gate). Open-loop schedules: both ants play the sled gait or the gate
gait unsteered, in its own quarter turn, for 40, 80, 120 or 200 steps then hold still, or for the
whole episode, at full scale and at 0.6 (20 policies).

| floor (20 episodes) | success once | at the end | moved | note |
|---|---:|---:|---:|---|
| zero actions | 0.00 | 0.00 | 0.00 | |
| random actions (uniform, seeded by the episode) | 0.00 | 0.00 | 0.30 | |
| constant actions (24 policies) | 0.00 | 0.00 | 0.00 | none above 0.05 |
| open-loop schedules, both ants (20 policies) | **0.00** | 0.00 | 0.89 (mean) | every one 0.00 |
| `random_skills` (the shipped `ant` skills drawn at random every 10 steps at the hierarchy's scale 0.6, `baselines.random_skills`'s defaults; skill seed 0) | 0.00 | 0.00 | **0.95** | |

(321 s beside one other job.) The shipped skills move the gate in 0.95 of the episodes (v1's sled:
0.05), so HER has moved goals to relabel. With the first posts (0.5 m) the best open-loop
schedule, the sled gait throughout at 0.6, landed 1 of 20 (0.05), and `random_skills` moved the
gate in 0.90.

**Difficulty ladder**: the main knob is the goals' spread (`goal_heading_change`, with
`goal_end_advance` wide enough for it); the default is the level that meets the planner, need-two
and floor targets of issue 24.

| level | pair x 0.6, once / at the end | worst floor (zero, random, 24 constant actions, 20 open-loop schedules), once / at the end |
|---|---:|---:|
| easier: turns 0.15-0.35 rad, each end 0.8-2.2 m (the gate candidate's goals) | 0.80 / 0.80 (10 seeds; first success at 199-351) | **0.10** / 0.05 (the sled gait for 120 steps at full scale; 3 of 20 schedules above 0.05) |
| **default: turns 0.3-0.6 rad, each end 0.8-3.0 m** | **0.95 / 0.95** | **0.00** / 0.00 (every one) |

(`python experiments/bar_planner.py --task two_ant_bar_push_v2 --robots both --action-scale 0.6
--episodes 10 --task-kwargs "{'goal_heading_change': (0.15, 0.35), 'goal_end_advance': (0.8,
2.2)}"`, 209 s, and `python experiments/bar_floors.py --task two_ant_bar_push_v2 --no-skills
--task-kwargs "{...}"`, 232 s, each beside one other job.) At the easier level an open-loop push
lands more goals, since the unsteered pair turns the gate by about as much as those goals ask;
the pair's two failures there (1000001, 1000004) end 0.40 and 0.56 m off.

**What CI checks** (`tests/test_card_figures.py`; `python -m pytest -m benchmark
tests/test_card_figures.py` runs every one of these checks on all 20 evaluation seeds, about an
hour on 2 cores): every floor above, zero, random and `random_skills` (the shipped skills every
10 steps at 0.6, which is also the hierarchy recipe's) on all 20 evaluation seeds, and each of the
24 constant actions and 20 open-loop schedules on the first 3 (1000000-1000002), each at most 0.05
(none of a subset); the pair's planner at x 0.6 on the first 5 (every one a success, both ants
pushing); each lone ant at its own post (`--spot end0`, `end1`) on the first (no success), the
walking and centre strategies only under `-m benchmark` (a lone ant's planner costs 1-3 minutes
an episode on 2 cores). `tests/test_bar_push.py` checks the gate's turn and its beam, the posts'
spacing against an ant's reach, the stored gate gait's push, the rest rule in `compute_reward`,
and three of the floors on all 20 evaluation seeds; `tests/test_bar_planner.py` a lone ant's
smaller search on one. The gate's own physics (its mass, slide and hinge friction) is pinned by
the push rollout of `tests/test_rollout_digests.py` and `tests/test_cross_cpu.py`.

## Arguments
`parallel_env(**kwargs)`, `env(**kwargs)` and `raw_env(**kwargs)` take the fields of
`TwoAntBarPushArguments`, which the env keeps as `env.arguments`. A bad value raises a
`ValueError` naming the argument, what was expected and what came; an unknown name, a `TypeError`.

The gate's depth is fixed (`BAR_WIDTH` 0.3 m) and its height (`GATE_HEIGHT` 1.3 m);
`span_clearance=None` gives a solid bar 0.4 m high.

## Version history
* v2: the bar is a light **gate** on a turning sled (3 kg, slide friction 0.2, 5.9 N; a hinge of
  0.5 N m with a moment of inertia of 0.3 kg m^2; 0.2 m posts at its ends and a beam 1.1 m up; v1: a
  30 kg sled that could not turn, 7.5 N, a solid 0.4 m bar); goals turn it by 0.3-0.6 rad either
  way with each end advancing 0.8-3.0 m (`goal_heading_change`, `goal_end_advance`; v1:
  `goal_distance` (1.0, 2.0) m straight ahead); success needs it at rest on the goal (`rest_speed`
  0.05 m/s, `rest_yaw_rate` 0.05 rad/s; the goal view carries its velocities, 7 entries, v1: 4);
  `heading_tolerance` 0.1 rad (v1: 0.15); the ants start 2.4 m behind the posts (v1: 1.35 m
  behind, 0.3 m in from each end); `state()` has the hinge (68 entries, v1: 66). Reason (issue 24):
  v1 gave a learner nothing to learn from: its sled moved only when both ants pushed near their
  best (its friction 7.5 N, the two ants' sustained push about 8.5 N, at full action scale; the
  hierarchy drives the ant at 0.6), so the shipped skills at random left it within 0.1 m of its
  start in 19 of 20 episodes and every learner scored 0.00; both ants playing the open-loop push
  gait scored 0.00 too, so its floors could not be told from its hardest level. The observation
  layout, actions and rewards are unchanged. v1's figures are in docs/history.md, marked v1.
  **Revised on 2026-12-24, while issue 24 was open**: the posts became 0.2 m long (were 0.5 m:
  inner faces 2.0 m apart, within an ant's reach of both), the ants' starts moved to behind the
  posts' centres (+-1.4 m, were +-1.25 m) and `ANT_GATE_GAIT` was searched again on the new gate.
  Reason: with the first posts a lone ant under the beam struck both with its feet and reached 2
  of 20 goals, above issue 24's 0.05. The figures of the first gate are in docs/history.md, each
  marked "0.5 m posts"; the shape of the spaces and every other default are as they were. The
  first gate is still `parallel_env(post_length=0.5, ant_start_offsets=((-1.25, 2.4), (1.25,
  2.4)))`: its seeded rollout gives the digest pinned for it before the revision (checked on the
  AMD EPYC VM); its planners used the gate gait searched on it (the git history of
  `coopskill_envs/scripted/ant_gaits.py`). It stays v2 because issue 24, still open, names v2 as
  the version that must hold these figures.
* v1 (retired: `two_ant_bar_push_v1`'s entry points raise an error naming v2;
  `TwoAntBarPushV1Env` keeps its dynamics): the bar is a sled (`sled` True) of 30 kg (v0: 4 kg)
  with a floor friction of 0.0255 (v0: 0.25), 7.5 N; it slides on two joints and cannot turn, and
  the goal heading is the start heading (`goal_heading_range` 0, v0: 0.3). Reason: in v0 no two
  ants were ever shown to move the bar to a goal through their own actuators, and one ant could
  turn it by one end (a pivot needs about half the friction), so walking it by pivots was a
  lone-ant strategy. Its planners, as its card reported them (20 evaluation episodes): both ants
  19/20, each lone ant 0/20 (docs/history.md).
* v0 (retired: `two_ant_bar_push_v0`'s entry points raise an error naming v1;
  `TwoAntBarPushV0Env` keeps its dynamics): first release, a free 4 kg bar of friction 0.25.
"""  # noqa: E501  (the env card, docs/envs/: kept as written, tables cannot wrap)

from __future__ import annotations

import dataclasses
import math
from typing import Any

import mujoco
import numpy as np

from coopskill_envs.arenas import floor_arena
from coopskill_envs.core.checks import check_range
from coopskill_envs.core.task_arguments import RenderArguments
from coopskill_envs.robots.ant import ANT_LEG_REACH, Ant
from coopskill_envs.tasks.bar import BarConfig, BarPushEnv, DiscRegion, RestRule, TurnGoals

#: Depth of the bar across its long axis, metres (a 0.2 m deep bar tipped over under random kicks).
BAR_WIDTH = 0.3
#: Height of the bar, metres: below the standing torso's centre (about 0.55 m).
BAR_HEIGHT = 0.4
#: v2's gate: the beam's underside above the floor (over a walking ant's torso, whose top stays
#: below 0.9 m), the gate's height and each post's length, metres. The posts are short so that
#: their inner faces stand 2.6 m apart, wider than an ant's 2.26 m from foot to foot: with 0.5 m
#: posts (2.0 m apart) a lone ant between them struck both and walked the gate to its goal.
GATE_CLEARANCE = 1.1
GATE_HEIGHT = 1.3
GATE_POST_LENGTH = 0.2
#: v2's gate: its moment of inertia about the vertical, kg m^2 (a uniform 3 kg gate's: 3.9).
YAW_INERTIA = 0.3
#: v2's ant starts, (along, behind) the bar's start centre, metres: behind the
#: posts' centres and far enough back that a post the other ant turns back does not reach an ant standing
#: still (at 1.35 m it did, and a lone ant then walked the gate about the idle ant as a pivot).
GATE_ANT_OFFSETS = ((-1.4, 2.4), (1.4, 2.4))
#: v2's goals: heading changes of 0.3-0.6 rad either way, each end advancing 0.8-3.0 m (the goal
#: centre 1.25-2.55 m ahead): wide against the tolerances, so that no fixed push lands many.
GOAL_HEADING_CHANGE = (0.3, 0.6)
GOAL_END_ADVANCE = (0.8, 3.0)
#: v2's rest rule: the centre under 5 cm/s and the yaw rate under 0.05 rad/s.
REST_SPEED = 0.05
REST_YAW_RATE = 0.05


def default_ant_offsets(bar_length: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """v1's ant starts: each ant 0.3 m in from one end of the bar and 1.35 m behind its centre line,
    metres."""
    along = bar_length / 2.0 - 0.3
    behind = BAR_WIDTH / 2.0 + 1.2
    return ((-along, behind), (along, behind))


def _check_ant_offsets(ant_start_offsets, bar_length: float) -> np.ndarray:
    """The ants' start offsets as a ``(2, 2)`` array; ``None``: v1's (:func:`default_ant_offsets`)."""
    offsets = np.asarray(
        default_ant_offsets(bar_length) if ant_start_offsets is None else ant_start_offsets,
        dtype=np.float64,
    )
    if offsets.shape != (2, 2) or not np.isfinite(offsets).all():
        raise ValueError(
            "ant_start_offsets must be two finite (along, behind) pairs, metres, got "
            f"{ant_start_offsets!r}"
        )
    if np.linalg.norm(offsets[0] - offsets[1]) < 2 * ANT_LEG_REACH:
        raise ValueError(
            f"ant_start_offsets must be at least {2 * ANT_LEG_REACH:.2f} m apart so the ants "
            f"start apart, got {offsets.tolist()}"
        )
    if np.any(offsets[:, 1] < BAR_WIDTH / 2.0 + ANT_LEG_REACH):
        raise ValueError(
            f"ant_start_offsets 'behind' values must be >= {BAR_WIDTH / 2 + ANT_LEG_REACH:.2f} m "
            f"so the ants start clear of the bar, got {offsets[:, 1].tolist()}"
        )
    return offsets


@dataclasses.dataclass(frozen=True, kw_only=True)
class _AntBarPushArguments(RenderArguments):
    """The arguments that every version takes, with v2's defaults and v2's words (its bar is the
    gate). A version's class adds its own fields, declares again those whose default it changed,
    and gives the ``bar_config`` and ``goal_rule`` that `_AntBarPush` builds the env from."""

    max_cycles: int = 600
    """steps per episode before truncation (30 s)"""
    bar_length: float = 3.0
    """gate length, post to post, m"""
    bar_mass: float = 3.0
    """gate mass, kg"""
    bar_friction: float = 0.2
    """floor friction coefficient: each slide joint resists with `bar_friction * bar_mass * g` (5.9 N); also
    the posts' contact friction with the ants"""
    position_tolerance: float = 0.3
    """success radius of the gate's centre, m"""
    heading_tolerance: float = 0.1
    """success bound of the heading error, rad"""
    bar_start_noise: tuple[float, float] = (0.1, 0.1)
    """uniform start noise on the gate's x-y (m) and heading (rad)"""
    ant_start_offsets: tuple[tuple[float, float], tuple[float, float]] | None = GATE_ANT_OFFSETS
    """each ant's (along, behind) offset from the gate's start centre, m (`None`: v1's, 0.3 m in from each end
    and 1.35 m behind)"""
    reset_noise_scale: float = 0.1
    """`Ant-v5`'s reset noise"""
    terminate_on_success: bool = True
    """end the episode at the first success step"""
    frame_skip: int = 5
    """physics steps (0.01 s each) per env step"""

    def __post_init__(self) -> None:
        self.goal_rule()


@dataclasses.dataclass(frozen=True, kw_only=True)
class TwoAntBarPushArguments(_AntBarPushArguments):
    """The arguments of v2 (`TwoAntBarPushEnv`): the table of its card."""

    turn_friction: float = 0.5
    """dry friction of the hinge about the gate's centre, N m"""
    span_clearance: float | None = GATE_CLEARANCE
    """height of the beam's underside above the floor, m (`None`: a solid bar, no posts)"""
    post_length: float = GATE_POST_LENGTH
    """each post's length along the gate, m (the posts' inner faces are `bar_length - 2 post_length` apart)"""
    yaw_inertia: float | None = YAW_INERTIA
    """the gate's moment of inertia about the vertical, kg m^2 (`None`: its geometry's)"""
    turn_limit: float | None = None
    """stops of the hinge at +- this angle from the start heading, rad (`None`: no stops)"""
    goal_heading_change: tuple[float, float] = GOAL_HEADING_CHANGE
    """range of the magnitude of the goal's heading change, either way, rad"""
    goal_end_advance: tuple[float, float] = GOAL_END_ADVANCE
    """range of each end's advance along the push direction, m (max - min must be at least `bar_length *
    sin(max heading change)`)"""
    rest_speed: float = REST_SPEED
    """success needs the gate's centre slower than this, m/s"""
    rest_yaw_rate: float = REST_YAW_RATE
    """success needs the gate's yaw rate under this in magnitude, rad/s"""

    def bar_config(self) -> BarConfig:
        """The gate as :class:`~coopskill_envs.tasks.bar.BarConfig` (which checks its numbers)."""
        return BarConfig(
            length=self.bar_length, width=BAR_WIDTH,
            height=BAR_HEIGHT if self.span_clearance is None else GATE_HEIGHT, mass=self.bar_mass,
            friction=self.bar_friction, sled=True, turn_friction=self.turn_friction,
            span_clearance=self.span_clearance, post_length=self.post_length,
            yaw_inertia=self.yaw_inertia, turn_limit=self.turn_limit,
        )

    def goal_rule(self) -> dict[str, Any]:
        """v2's goals and success rule as `BarPushEnv` takes them (turning goals, the rest rule),
        and the farthest goal centre from the start, m (``goal_reach``)."""
        try:
            goals = TurnGoals(heading_change=self.goal_heading_change, end_advance=self.goal_end_advance)
            goals.check_fits(self.bar_length)
        except (TypeError, ValueError) as error:
            raise ValueError(f"goal_heading_change / goal_end_advance: {error}") from None
        try:
            rest = RestRule(max_speed=self.rest_speed, max_yaw_rate=self.rest_yaw_rate)
        except (TypeError, ValueError) as error:
            raise ValueError(f"rest_speed / rest_yaw_rate: {error}") from None
        # The goal centre advances at most the larger end advance, along a chord that the half
        # turn tilts.
        reach = goals.end_advance[1] / math.cos(0.5 * goals.heading_change[1])
        return {"goals": goals, "rest": rest, "goal_distance": None, "goal_heading_range": None,
                "goal_reach": reach}


@dataclasses.dataclass(frozen=True, kw_only=True)
class TwoAntBarPushV1Arguments(_AntBarPushArguments):
    """The arguments of the retired v1 (`TwoAntBarPushV1Env`): a 30 kg sled that cannot turn, goals
    straight ahead, success at the first step on the goal. The docstrings it does not declare
    again are v2's: their gate is this version's solid bar."""

    max_cycles: int = 1000
    """steps per episode before truncation (50 s)"""
    bar_mass: float = 30.0
    bar_friction: float = 0.0255
    """floor friction coefficient of the bar: the sled's joints resist sliding with `bar_friction * bar_mass *
    g` (7.5 N); also its contact friction with the ants"""
    heading_tolerance: float = 0.15
    ant_start_offsets: tuple[tuple[float, float], tuple[float, float]] | None = None
    sled: bool = True
    """the bar slides on x and y joints and cannot turn or tip (False: v0's free bar, whose floor friction is
    a contact's)"""
    goal_distance: tuple[float, float] = (1.0, 2.0)
    """range of the goal centre's distance from the start centre, m"""
    goal_heading_range: float = 0.0
    """largest goal heading change, rad (a sled keeps its heading)"""

    def bar_config(self) -> BarConfig:
        """The bar as :class:`~coopskill_envs.tasks.bar.BarConfig` (which checks its numbers)."""
        return BarConfig(
            length=self.bar_length, width=BAR_WIDTH, height=BAR_HEIGHT, mass=self.bar_mass,
            friction=self.bar_friction, sled=bool(self.sled),
        )

    def goal_rule(self) -> dict[str, Any]:
        """v1's goals and success rule as `BarPushEnv` takes them (it checks them): straight ahead,
        no rest rule."""
        goal_distance = check_range("goal_distance", self.goal_distance, minimum=0.0)
        return {"goal_distance": goal_distance, "goal_heading_range": self.goal_heading_range,
                "goal_reach": goal_distance[1]}


@dataclasses.dataclass(frozen=True, kw_only=True)
class TwoAntBarPushV0Arguments(TwoAntBarPushV1Arguments):
    """The arguments of the retired v0 (`TwoAntBarPushV0Env`): v1's, with the defaults that v1
    changed (a free 4 kg bar that turns)."""

    bar_mass: float = 4.0
    bar_friction: float = 0.25
    sled: bool = False
    goal_heading_range: float = 0.3


class _AntBarPush(BarPushEnv):
    """The floor, the ants and the bar of every version; the versions differ in the bar (their
    arguments' ``bar_config``), their goal and success rules (``goal_rule``) and their defaults
    (their public classes below)."""

    def __init__(self, **kwargs: Any) -> None:
        args = self.arguments = self.Arguments(**kwargs)
        bar = args.bar_config()
        offsets = _check_ant_offsets(args.ant_start_offsets, bar.length)
        self.ant_start_offsets = offsets
        # Start layout in the world: bar at the origin along x, ants on its -y side.
        starts = np.column_stack((offsets[:, 0], -offsets[:, 1]))
        robots = [
            Ant(f"ant_{i}", index=i, base_pos=starts[i], base_yaw=math.pi / 2,
                reset_noise_scale=args.reset_noise_scale)
            for i in range(2)
        ]
        rule = args.goal_rule()
        self._goal_reach = rule.pop("goal_reach")
        self._view_radius = bar.length / 2.0 + self._goal_reach
        super().__init__(
            robots=robots,
            robot_root_bodies=[f"ant_{i}/torso" for i in range(2)],
            bar=bar, bar_rest_height=0.0, bar_start=(0.0, 0.0, 0.0), push_direction=math.pi / 2,
            bar_start_noise=args.bar_start_noise, **rule,
            position_tolerance=args.position_tolerance, heading_tolerance=args.heading_tolerance,
            terminate_on_success=args.terminate_on_success, frame_skip=args.frame_skip,
            max_cycles=args.max_cycles, render_mode=args.render_mode, width=args.width,
            height=args.height, camera_name="overview", render_preset=args.render_preset,
            ezpickle_kwargs=args.as_kwargs(),
        )

    @property
    def pose_region(self) -> DiscRegion:
        # Every corner of every pose the task draws: the farthest goal centre, its start noise,
        # then the bar's half diagonal.
        reach = self._goal_reach + math.sqrt(2.0) * self.bar_start_noise[0]
        return DiscRegion(reach + math.hypot(self.bar.length / 2.0, self.bar.width / 2.0))

    def _start_keep_out(self) -> list[tuple[np.ndarray, float]]:
        # A leg's reach along x or y (its tip is 0.8 m out along both): a bar given closer to an
        # ant's start would start inside its legs. Every start the task draws keeps farther away.
        return [(robot.base_pos[:2], ANT_LEG_REACH / math.sqrt(2.0)) for robot in self.robots]

    def _build_scene(self) -> mujoco.MjSpec:
        scene = floor_arena(view_radius=self._view_radius)
        # Look at the middle of the push, not at the origin.
        camera = scene.camera("overview")
        camera.pos[1] += 0.3 * self._view_radius
        self._add_bar(scene)
        return scene


class TwoAntBarPushEnv(_AntBarPush, name="two_ant_bar_push_v2", render_fps=20,
                       arguments=TwoAntBarPushArguments):
    """Two ants push a gate on a turning sled to a goal pose that turns it, and leave it at rest
    there; see the module docstring for the env card (v2).

    The gate (:class:`~coopskill_envs.tasks.bar.BarConfig`'s ``span_clearance``): a post at each end
    and a beam 1.1 m up between them, so that an ant walks under it and the posts are the only
    pushing surfaces; a sled on x and y slides (``bar_friction * bar_mass * g`` each) and a hinge
    about its centre (``turn_friction``, N m) with a small moment of inertia (``yaw_inertia``): a
    push at one post turns it about its centre and moves the centre little, pushes at both posts
    move it. Goals: :class:`~coopskill_envs.tasks.bar.TurnGoals`; success: the pose within the
    tolerances and at rest (:class:`~coopskill_envs.tasks.bar.RestRule`)."""


class TwoAntBarPushV1Env(_AntBarPush, name="two_ant_bar_push_v1", render_fps=20,
                         arguments=TwoAntBarPushV1Arguments):
    """The retired v1 of the task (a 30 kg sled that cannot turn, goals straight ahead): its public
    module raises, this class keeps its dynamics reproducible (its pinned rollout digest, its
    measurements in docs/history.md and in the v2 card's version history)."""


class TwoAntBarPushV0Env(TwoAntBarPushV1Env, name="two_ant_bar_push_v0",
                         arguments=TwoAntBarPushV0Arguments):
    """The retired v0 of the task (`TwoAntBarPushV0Arguments`: a free 4 kg bar that turns): its
    public module raises, this class keeps its dynamics reproducible (its pinned rollout digest,
    its measurements in docs/history.md)."""
