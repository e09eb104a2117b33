"""The bar-push planner of `coopskill_envs.scripted` (the figures of `experiments/bar_planner.py`;
the cards' own planners, the pairs and every lone strategy, are in tests/test_card_figures.py): a
lone arm without presses does not solve two_manipulator_bar_push_v2, pushing or walking the bar; on
the retired v0 a lone arm pressing on the bar's top solved it, and the same presses fail on the
retired v1. On two_ant_bar_push_v2's gate a lone ant at full scale with a smaller search does not.
(The retired ant v1's planner figures are in docs/history.md; its dynamics are pinned by its
rollout digest.)"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import command_module

from baselines.run.evaluation import eval_seeds
from coopskill_envs import two_ant_bar_push_v2, two_manipulator_bar_push_v2
from coopskill_envs.scripted import (
    MACRO_STEP_LIMIT,
    ArmMacro,
    ArmPush,
    PushPlanner,
    arm_macros,
    mirror_ant_action,
    turn_ant_action,
)
from coopskill_envs.tasks.two_manipulator_bar_push import (
    TwoManipulatorBarPushV0Env,
    TwoManipulatorBarPushV1Env,
)

SEEDS = eval_seeds(2)


@pytest.fixture(scope="module")
def arm_env():
    return two_manipulator_bar_push_v2.parallel_env()


def run_macros(env, seed: int, pushes: list[ArmPush]) -> dict:
    """Arm 0 runs ``pushes`` one after the other, cycling, until the episode ends; arm 1 is inert."""
    env.reset(seed=seed)
    info, k = {}, 0
    while env.agents:
        act = ArmMacro([pushes[k % len(pushes)], None]).runner(env)
        k += 1
        for _ in range(MACRO_STEP_LIMIT):
            actions, done = act(env)
            if done or not env.agents:
                break
            *_, infos = env.step(actions)
            info = infos["arm_0"]
    return {**info, "macros": k}


def test_a_lone_arm_planner_fails_on_the_same_seeds(arm_env):
    planner = PushPlanner(arm_env, lambda e: arm_macros(e, [1], press=False))
    result = planner.run_episode(seed=SEEDS[0])
    assert not result.success, result.macros
    assert result.info["contact_impulse_shares"].tolist() == [0.0, 1.0]


def test_a_lone_arm_walking_the_bar_fails(arm_env):
    """Push the end forward, pull back nearest the centre from the goal side, again and again."""
    info = run_macros(arm_env, SEEDS[0], [ArmPush(0.38, 1, 0.03), ArmPush(0.2, -1, 0.01)])
    assert info["macros"] >= 3 and not info["is_success"]
    assert info["bar_distance"] > 0.05


def test_pressing_on_the_top_solved_v0_with_one_arm_and_fails_on_v1():
    """v0's hole: one arm pressed on its end of the bar and dragged it there; v1's arms work
    under the bar's top (as v2's)."""
    v0 = TwoManipulatorBarPushV0Env()
    planner = PushPlanner(v0, lambda e: arm_macros(e, [0]))
    result = planner.run_episode(seed=SEEDS[1])
    assert result.success
    assert any(m.pushes[0].press is not None for m in result.macros)
    np.testing.assert_array_equal(result.info["contact_impulse_shares"], [1.0, 0.0])
    presses = [m.pushes[0] for m in result.macros]
    assert not run_macros(TwoManipulatorBarPushV1Env(), SEEDS[1], presses)["is_success"]


def test_the_retired_v0_names_its_successor():
    from coopskill_envs import load_env_module, two_manipulator_bar_push_v0
    from coopskill_envs.core.errors import RetiredEnvError

    for make in (two_manipulator_bar_push_v0.parallel_env, two_manipulator_bar_push_v0.env):
        with pytest.raises(RetiredEnvError, match="two_manipulator_bar_push_v1"):
            make()
    with pytest.raises(ImportError, match="use two_manipulator_bar_push_v1"):
        load_env_module("two_manipulator_bar_push_v0")


def test_the_retired_v1_names_v2():
    from coopskill_envs import load_env_module, two_manipulator_bar_push_v1
    from coopskill_envs.core.errors import RetiredEnvError

    for make in (two_manipulator_bar_push_v1.parallel_env, two_manipulator_bar_push_v1.env,
                 two_manipulator_bar_push_v1.raw_env):
        with pytest.raises(RetiredEnvError, match="use two_manipulator_bar_push_v2"):
            make()
    with pytest.raises(ImportError, match="use two_manipulator_bar_push_v2"):
        load_env_module("two_manipulator_bar_push_v1")


def test_ant_gait_turns_and_mirror_are_symmetries():
    action = np.random.default_rng(0).uniform(-1, 1, 8)
    np.testing.assert_array_equal(turn_ant_action(action, 4), action)
    np.testing.assert_array_equal(mirror_ant_action(mirror_ant_action(action)), action)
    turned = turn_ant_action(action, 1)
    # hip_1 (index 2) goes to hip_2 (4); ankle_1 (3) to ankle_2 (5) with its sign turned.
    assert turned[4] == action[2] and turned[5] == -action[3]


# --- v2: the gate (issue 24; the env card) ----------------------------------------------------
#: Evaluation seeds on which the benchmark's pair planner at x 0.6 reaches the goal early (at
#: steps 290 and 239 of 600; docs/envs/two_ant_bar_push.md).
GATE_SEEDS = [eval_seeds(20)[3], eval_seeds(20)[6]]


def _small_gate_planner(env, ants, *, scale: float = 1.0) -> PushPlanner:
    """The benchmark's gate planner cut down for a test: the gate's gait in 3 of its quarter turns
    (its own and the two beside it), as it is or mirrored, or standing still, per pushing ant, in
    macros of 10 steps (49 macros per choice for two ants, 7 for one; the benchmark's 121)."""
    from coopskill_envs.scripted import (
        ANT_GATE_GAIT,
        ANT_GATE_GAIT_TURNS,
        AntPushScore,
        ScaledMacro,
        ant_gait_macros,
    )
    from coopskill_envs.scripted.ant_planner import GATE_MACRO_STEPS

    gaits = [(ANT_GATE_GAIT, (ANT_GATE_GAIT_TURNS + k) % 4, mirrored)
             for k in (-1, 0, 1) for mirrored in (False, True)]
    post = 1.0 - env.bar.post_length / env.bar.length
    spots = tuple((-post, post)[i] if i in ants else None for i in range(2))

    def candidates(e):
        macros = ant_gait_macros(e, ants, gaits, steps=GATE_MACRO_STEPS, idle=True)
        return [ScaledMacro(m, scale) for m in macros] if scale != 1.0 else macros

    return PushPlanner(env, candidates, score=AntPushScore(spots, approach=0.3, ends=True),
                       stop_on_success=True)


@pytest.mark.parametrize("ant", [0, 1])
def test_a_lone_ant_does_not_push_the_gate_to_its_goal(ant):
    """The same small planner at full action scale with one ant (the other inert): a push at one
    post turns the gate about its centre, and the episode runs out."""
    env = two_ant_bar_push_v2.parallel_env()
    result = _small_gate_planner(env, [ant]).run_episode(seed=GATE_SEEDS[0])
    assert not result.success_once
    assert result.steps == env.max_cycles
    assert result.info["bar_distance"] > 2 * env.position_tolerance
    assert result.info["contact_impulse_shares"][ant] > 0.9


@pytest.mark.parametrize(("retired", "successor"), [
    ("two_ant_bar_push_v0", "two_ant_bar_push_v1"), ("two_ant_bar_push_v1", "two_ant_bar_push_v2"),
])
def test_the_retired_ant_versions_name_their_successors(retired, successor):
    import importlib

    from coopskill_envs import load_env_module
    from coopskill_envs.core.errors import RetiredEnvError

    module = importlib.import_module(f"coopskill_envs.{retired}")
    for make in (module.parallel_env, module.env, module.raw_env):
        with pytest.raises(RetiredEnvError, match=f"use {successor}"):
            make()
    with pytest.raises(ImportError, match=f"use {successor}"):
        load_env_module(retired)


def test_every_retired_version_keeps_its_task_class_and_current_ones_are_found_too():
    import coopskill_envs
    from coopskill_envs.core.errors import RetiredEnvError

    retired = coopskill_envs.retired_envs()
    assert {"two_ant_bar_push_v0", "two_ant_bar_push_v1", "two_manipulator_bar_push_v0",
            "two_manipulator_bar_push_v1"} <= set(retired)
    assert not set(retired) & set(coopskill_envs.list_envs())
    for name in retired:
        with pytest.raises(RetiredEnvError):
            coopskill_envs.load_env_module(name).parallel_env()
        assert coopskill_envs.task_class(name).metadata["name"] == name
    for name in coopskill_envs.list_envs():
        assert coopskill_envs.task_class(name) is type(coopskill_envs.load_env_module(name).parallel_env())
    with pytest.raises(ValueError, match="task must be one of .*got 'two_ant_dance_v9'"):
        coopskill_envs.task_class("two_ant_dance_v9")


def test_the_planners_step_trace_records_the_gate_the_ants_and_their_impulses(tmp_path, monkeypatch):
    """``experiments/bar_planner.py --trace``: one row per real env step with the gate's pose, each
    ant's base, each ant's contact impulse in that step (the increase of the env's own
    ``contact_impulse``) and its contact forces on the gate's posts and beam."""
    module = command_module("experiments/bar_planner.py", monkeypatch)
    env = module.make_task("two_ant_bar_push_v2", {})
    trace = module.StepTrace(env)
    env.reset(seed=3, options={"bar": (0.0, -1.2, 0.0)})  # the gate's back face within ant_0's legs
    rng = np.random.default_rng(0)
    impulses = []
    for _ in range(30):
        *_, infos = env.step({a: rng.uniform(-1, 1, 8) for a in env.possible_agents})
        impulses.append([infos[a]["contact_impulse"] for a in env.possible_agents])
    out = tmp_path / "trace.csv"
    trace.write(out)
    header = out.read_text().splitlines()[0].split(",")
    rows = np.loadtxt(out, delimiter=",", skiprows=1)
    assert header[:4] == ["step", "bar_x", "bar_y", "bar_heading"]
    assert header[-6:] == [f"ant_{i}_on_bar{suffix}_N" for i in (0, 1) for suffix in ("", "_1", "_2")]
    assert rows.shape == (30, len(header))
    np.testing.assert_array_equal(rows[:, 0], np.arange(1, 31))
    np.testing.assert_allclose(rows[-1, 1:4], env.bar_pose(), atol=1e-4)
    np.testing.assert_allclose(rows[:, 4:6][-1], env.data.body("ant_0/torso").xpos[:2], atol=1e-4)
    np.testing.assert_allclose(np.cumsum(rows[:, 8:10], axis=0), impulses, atol=1e-3)
    # ant_0 reaches its post (the gate's local -x end, "bar"); ant_1, 2.6 m away, touches nothing.
    assert rows[:, 8].sum() > 0.0 and rows[:, 9].sum() == 0.0
    assert (rows[:, 10] > 0).any() and not (rows[:, 13:] > 0).any()


@pytest.mark.parametrize("idle", [False, True])
def test_skill_macros_spread_the_directions_and_add_an_idle_choice_per_robot(arm_env, idle, monkeypatch):
    planner = command_module("experiments/bar_planner.py", monkeypatch)
    macros = planner.skill_macros(arm_env, [0, 1], directions=4, interval=5, primitive="arm_object",
                                  idle=idle)(arm_env)
    per_robot = 4 + idle
    assert len(macros) == per_robot**2
    assert sum(all(z is None for z in m.skills) for m in macros) == int(idle)  # both idle once
    lone = planner.skill_macros(arm_env, [1], directions=4, interval=5, primitive="arm_object",
                                idle=idle)(arm_env)
    assert len(lone) == per_robot and all(m.skills[0] is None for m in lone)


def test_skill_macros_try_each_direction_at_each_speed_for_primitives_of_the_ball(arm_env, monkeypatch):
    import primitives

    planner = command_module("experiments/bar_planner.py", monkeypatch)
    with pytest.raises(ValueError, match=r"--speeds \[0.0, 1.0\]: primitives of the sphere \(\['metra'\]\)"):
        planner.skill_macros(arm_env, [0, 1], directions=4, interval=5, primitive="arm_object",
                             speeds=(0.0, 1.0))
    ball = primitives.load("arm_object")
    ball.skill_space = "ball"  # a stand-in: the shipped weights, read as a primitive of the ball
    monkeypatch.setattr(primitives, "load", lambda name: ball)
    macros = planner.skill_macros(arm_env, [0, 1], directions=4, interval=5, primitive="arm_object",
                                  speeds=(0.0, 0.5, 1.0))(arm_env)
    assert len(macros) == (4 * 2 + 1) ** 2  # 4 directions at 2 speeds and z = 0, per arm
    lengths = sorted({round(float(np.linalg.norm(m.skills[0])), 6) for m in macros})
    assert lengths == [0.0, 0.5, 1.0]
    with pytest.raises(ValueError, match="distinct skill lengths in"):
        planner.skill_macros(arm_env, [0], directions=4, interval=5, primitive="arm_object",
                             speeds=(0.5, 1.5))
