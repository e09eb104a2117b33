"""The contract every registered task keeps; a new task joins by being listed in `list_envs()`."""

from __future__ import annotations

import pickle
import re
import subprocess
import sys
import textwrap

import gymnasium
import mujoco
import numpy as np
import pettingzoo
import pytest
from gymnasium.utils.passive_env_checker import check_action_space, check_observation_space
from helpers import info_fingerprint, rollout_digest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pettingzoo.test import (
    api_test,
    max_cycles_test,
    parallel_api_test,
    parallel_seed_test,
    state_test,
)

import coopskill_envs
from coopskill_envs.core import ActionError, UnknownAgentError
from coopskill_envs.cross_cpu import random_actions
from coopskill_envs.tasks.bar import at_rest

pytestmark = pytest.mark.filterwarnings("ignore:.*infinity.*:UserWarning")


# --- PettingZoo's own test suite ----------------------------------------------------------------
def test_parallel_api(env_module):
    parallel_api_test(env_module.parallel_env(), num_cycles=1000)


def test_aec_api(env_module):
    api_test(env_module.env(), num_cycles=300)


def test_parallel_seed(env_module):
    parallel_seed_test(env_module.parallel_env, num_cycles=200)


def test_max_cycles(env_module):
    max_cycles_test(env_module)


def test_state(env_module):
    state_test(env_module.env(), env_module.parallel_env())


def test_registered_with_pettingzoo(env_module):
    name = env_module.__name__.rpartition(".")[2]
    env = pettingzoo.make("parallel", coopskill_envs.registry_id(name))
    assert type(env) is type(env_module.raw_env())
    env.close()


# --- Spaces -------------------------------------------------------------------------------------
def test_spaces_are_valid_and_cached(parallel_env):
    for agent in parallel_env.possible_agents:
        check_observation_space(parallel_env.observation_space(agent))
        check_action_space(parallel_env.action_space(agent))
        assert parallel_env.observation_space(agent) is parallel_env.observation_space(agent)
        assert parallel_env.action_space(agent) is parallel_env.action_space(agent)
    check_observation_space(parallel_env.state_space)
    observations, _ = parallel_env.reset(seed=0)
    for agent, observation in observations.items():
        assert parallel_env.observation_space(agent).contains(observation)
    assert parallel_env.state_space.contains(parallel_env.state())


def test_unknown_agent_space_raises(parallel_env):
    with pytest.raises(UnknownAgentError, match="nobody"):
        parallel_env.observation_space("nobody")
    with pytest.raises(ValueError, match="nobody"):
        parallel_env.action_space("nobody")


def test_observations_do_not_share_memory(parallel_env):
    observations, _ = parallel_env.reset(seed=1)
    arrays = list(observations.values())
    observations2, *_ = parallel_env.step(random_actions(parallel_env, np.random.default_rng(0)))
    arrays += list(observations2.values()) + [parallel_env.state()]
    for i, a in enumerate(arrays):
        for b in arrays[i + 1:]:
            assert not np.shares_memory(a, b)
        assert not np.shares_memory(a, parallel_env.data.qpos)
        assert not np.shares_memory(a, parallel_env.data.qvel)


def test_observation_is_own_proprioception_then_task_part(parallel_env):
    """The fused observation code gives, bit for bit, each robot's `proprioception()` (the
    single-robot skill envs' observation) followed by its row of `_task_observations()`."""
    observations, _ = parallel_env.reset(seed=3)
    rng = np.random.default_rng(3)
    for _ in range(20):
        task_part = parallel_env._task_observations()
        for i, robot in enumerate(parallel_env.robots):
            own = robot.proprioception(parallel_env.data)
            np.testing.assert_array_equal(
                observations[robot.name], np.concatenate((own, task_part[i]))
            )
        observations, *_ = parallel_env.step(random_actions(parallel_env, rng))


def test_batched_action_writer_matches_each_robots_apply_action(parallel_env):
    env = parallel_env
    env.reset(seed=4)
    rng = np.random.default_rng(4)
    for _ in range(5):
        actions = np.stack([rng.uniform(-1.2, 1.2, env._action_dim) for _ in env.robots]).clip(-1, 1)
        one_by_one = mujoco.MjData(env.model)
        mujoco.mj_copyData(one_by_one, env.model, env.data)
        for robot, action in zip(env.robots, actions):
            robot.apply_action(one_by_one, action)
        env._write_actions(env.data, actions)
        np.testing.assert_array_equal(env.data.ctrl, one_by_one.ctrl)
        np.testing.assert_array_equal(env.data.mocap_pos, one_by_one.mocap_pos)
        mujoco.mj_step(env.model, env.data, nstep=env.frame_skip)


def test_batched_position_reader_matches_each_robots_position(parallel_env):
    env = parallel_env
    env.reset(seed=5)
    rng = np.random.default_rng(5)
    for _ in range(5):
        expected = np.concatenate([robot.position(env.data) for robot in env.robots])
        assert env._read_positions(env.data) == expected.tolist()
        env.step(random_actions(env, rng))


# --- Determinism --------------------------------------------------------------------------------
def test_same_seed_same_trajectory_bitwise(env_module):
    """Two instances, same seed, 600 steps: observations, rewards, flags and infos are identical."""
    envs = [env_module.parallel_env(), env_module.parallel_env()]
    rngs = [np.random.default_rng(7), np.random.default_rng(7)]
    first = [env.reset(seed=123) for env in envs]
    for agent in envs[0].possible_agents:
        assert first[0][0][agent].tobytes() == first[1][0][agent].tobytes()
    episode = 0
    for _ in range(600):
        if not envs[0].agents:
            episode += 1
            for env in envs:
                env.reset(seed=123 + episode)
        results = [env.step(random_actions(env, rng)) for env, rng in zip(envs, rngs)]
        (o0, r0, te0, tr0, i0), (o1, r1, te1, tr1, i1) = results
        for agent in envs[0].possible_agents:
            assert o0[agent].tobytes() == o1[agent].tobytes()
            assert r0[agent] == r1[agent] and te0[agent] == te1[agent] and tr0[agent] == tr1[agent]
            assert info_fingerprint(i0[agent]) == info_fingerprint(i1[agent])
    for env in envs:
        env.close()


def test_the_lean_step_is_step_without_its_dicts(env_module):
    """`step_rows` (what the baselines' wrappers step) follows `step`'s trajectory bit for bit, and
    its `proprioception`, `observations` and `infos` are what `step` returns; 300 steps, with
    episodes ending on the way."""
    envs = [env_module.parallel_env(max_cycles=60) for _ in range(3)]
    rngs = [np.random.default_rng(3), np.random.default_rng(3)]
    for env in envs:
        env.reset(seed=9)
    full, lean, bounded = envs
    size = full.robots[0].proprioception_size
    for step in range(300):
        if not full.agents:
            for env in envs:
                env.reset(seed=9 + step)
        actions = random_actions(full, rngs[0])
        drawn = random_actions(lean, rngs[1])
        rows = np.stack([drawn[agent] for agent in lean.possible_agents])
        observations, rewards, terminations, truncations, infos = full.step(actions)
        success, terminated, truncated = lean.step_rows(rows)
        # The unchecked step of rows within the action spaces (the hierarchy's path): the same.
        assert bounded.step_bounded_rows(rows.astype(np.float64)) == (success, terminated, truncated)
        assert bounded.state().tobytes() == lean.state().tobytes()
        reward = lean.compute_reward(lean.achieved_goal(), lean.desired_goal(), None)
        assert bounded.goal_reached == (reward > 0)
        first = full.possible_agents[0]
        assert (success, terminated, truncated) == (
            rewards[first] > 0, terminations[first], truncations[first])
        assert lean.agents == full.agents
        lean_observations, lean_infos = lean.observations(), lean.infos()
        for i, agent in enumerate(full.possible_agents):
            assert observations[agent].tobytes() == lean_observations[agent].tobytes()
            assert lean.proprioception()[i].tobytes() == observations[agent][:size].tobytes()
            assert info_fingerprint(infos[agent]) == info_fingerprint(lean_infos[agent])
    for env in envs:
        env.close()


@pytest.mark.parametrize("rows, message", [
    ("list", r"one array of shape \(2, \d+\)"), ("shape", r"one array of shape"),
    ("nan", "agent '.*': action has non-finite values"), ("text", "dtype <U1"),
])
def test_the_lean_step_refuses_bad_rows_before_anything_changes(parallel_env, rows, message):
    parallel_env.reset(seed=0)
    before = parallel_env.state().tobytes()
    n, size = len(parallel_env.possible_agents), parallel_env.robots[0].action_size
    bad = {"list": [[0.0] * size] * n, "shape": np.zeros((n, size + 1)),
           "nan": np.where(np.arange(size) == 1, np.nan, np.zeros((n, size))),
           "text": np.full((n, size), "a")}[rows]
    with pytest.raises(ActionError, match=message):
        parallel_env.step_rows(bad)
    assert parallel_env.state().tobytes() == before


def test_same_seed_same_trajectory_in_another_process(env_module):
    script = textwrap.dedent(
        f"""
        import sys
        sys.path.insert(0, {str(__import__("pathlib").Path(__file__).parent)!r})
        from helpers import rollout_digest
        import coopskill_envs
        print(rollout_digest(coopskill_envs.load_env_module({env_module.__name__.rpartition(".")[2]!r}),
                             seed=5, steps=300))
        """
    )
    child = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True, timeout=300
    )
    assert child.stdout.strip() == rollout_digest(env_module, seed=5, steps=300)


def test_different_seeds_differ(env_module):
    assert rollout_digest(env_module, seed=1, steps=20) != rollout_digest(env_module, seed=2, steps=20)


def test_pickle_round_trip(parallel_env):
    clone = pickle.loads(pickle.dumps(parallel_env))
    assert type(clone) is type(parallel_env)
    assert clone.possible_agents == parallel_env.possible_agents
    a, _ = parallel_env.reset(seed=3)
    b, _ = clone.reset(seed=3)
    for agent in a:
        np.testing.assert_array_equal(a[agent], b[agent])
    clone.close()


def test_render_preset_is_an_argument_that_survives_pickling(env_module):
    env = env_module.parallel_env(render_preset="fast")
    clone = pickle.loads(pickle.dumps(env))
    assert env.render_preset == clone.render_preset == "fast"
    with pytest.raises(ValueError, match="render_preset must be one of"):
        env_module.parallel_env(render_preset="pretty")
    env.close()
    clone.close()


# --- Goal view ----------------------------------------------------------------------------------
def test_compute_reward_matches_env_reward(env_module):
    env = env_module.parallel_env()
    rng = np.random.default_rng(0)
    achieved, desired, rewards = [], [], []
    for episode in range(3):
        env.reset(seed=episode)
        while env.agents:
            _, reward, _, _, info = env.step(random_actions(env, rng))
            agent = env.possible_agents[0]
            step_reward = env.compute_reward(env.achieved_goal(), env.desired_goal(), info[agent])
            assert step_reward == reward[agent]
            assert all(r == reward[agent] for r in reward.values())
            assert info[agent]["is_success"] == (reward[agent] == 1.0)
            achieved.append(env.achieved_goal())
            desired.append(env.desired_goal())
            rewards.append(reward[agent])
    batched = env.compute_reward(np.stack(achieved), np.stack(desired), None)
    np.testing.assert_array_equal(batched, np.asarray(rewards))
    # a goal that is the achieved state itself is reached, batched too (under a bar task's rest
    # rule, where the bar is at rest: a moving bar on its goal pose has not succeeded)
    achieved = np.stack(achieved)
    expected = np.ones(len(achieved))
    if getattr(env, "rest", None) is not None:
        expected = at_rest(achieved[:, 4], achieved[:, 5], achieved[:, 6], rule=env.rest).astype(float)
        assert 0 < expected.sum() < len(expected)  # both cases occur
    np.testing.assert_array_equal(env.compute_reward(achieved, achieved, None), expected)
    env.close()


# --- Bad input ----------------------------------------------------------------------------------
def _snapshot(env) -> tuple:
    return (env.state().tobytes(), env.data.time, env._cycle, tuple(env.agents))


def _valid_actions(env) -> dict[str, np.ndarray]:
    return {agent: np.zeros(env.action_space(agent).shape, np.float32) for agent in env.agents}


_bad_input_settings = settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


@_bad_input_settings
@given(data=st.data())
def test_wrong_shape_raises_and_leaves_state(parallel_env, data):
    parallel_env.reset(seed=0)
    agent = data.draw(st.sampled_from(parallel_env.possible_agents))
    expected = parallel_env.action_space(agent).shape
    shape = data.draw(
        st.lists(st.integers(0, 9), min_size=0, max_size=3).map(tuple).filter(lambda s: s != expected)
    )
    actions = _valid_actions(parallel_env)
    actions[agent] = np.zeros(shape)
    before = _snapshot(parallel_env)
    with pytest.raises(
        ActionError,
        match=rf"agent '{agent}'.*shape {re.escape(str(shape))}.*expected {re.escape(str(expected))}",
    ):
        parallel_env.step(actions)
    assert _snapshot(parallel_env) == before


@_bad_input_settings
@given(data=st.data(), bad=st.sampled_from([np.nan, np.inf, -np.inf]))
def test_non_finite_raises_and_leaves_state(parallel_env, data, bad):
    parallel_env.reset(seed=0)
    agent = data.draw(st.sampled_from(parallel_env.possible_agents))
    size = parallel_env.action_space(agent).shape[0]
    index = data.draw(st.integers(0, size - 1))
    actions = _valid_actions(parallel_env)
    actions[agent][index] = bad
    before = _snapshot(parallel_env)
    with pytest.raises(ActionError, match=rf"agent '{agent}'.*non-finite"):
        parallel_env.step(actions)
    assert _snapshot(parallel_env) == before


@_bad_input_settings
@given(data=st.data())
def test_missing_or_unknown_agent_raises(parallel_env, data):
    parallel_env.reset(seed=0)
    actions = _valid_actions(parallel_env)
    if data.draw(st.booleans()):
        missing = data.draw(st.sampled_from(parallel_env.possible_agents))
        del actions[missing]
        pattern = rf"missing \['{missing}'\]"
    else:
        stranger = data.draw(st.text(min_size=1, max_size=8).filter(lambda s: s not in actions))
        actions[stranger] = np.zeros(parallel_env.action_space(parallel_env.possible_agents[0]).shape)
        pattern = "unknown"
    before = _snapshot(parallel_env)
    with pytest.raises(ActionError, match=pattern):
        parallel_env.step(actions)
    assert _snapshot(parallel_env) == before


@pytest.mark.parametrize(
    "dtype", [np.complex128, object, "U3", np.float128 if hasattr(np, "float128") else object]
)
def test_unsafe_dtype_raises(parallel_env, dtype):
    parallel_env.reset(seed=0)
    actions = _valid_actions(parallel_env)
    agent = parallel_env.possible_agents[-1]
    actions[agent] = np.zeros(parallel_env.action_space(agent).shape, dtype=dtype)
    before = _snapshot(parallel_env)
    with pytest.raises(ActionError, match=rf"agent '{agent}'.*dtype"):
        parallel_env.step(actions)
    assert _snapshot(parallel_env) == before


def test_not_a_dict_raises(parallel_env):
    parallel_env.reset(seed=0)
    with pytest.raises(ActionError, match="dict"):
        parallel_env.step([np.zeros(3)])


def test_out_of_range_actions_are_clipped(env_module):
    envs = [env_module.parallel_env(), env_module.parallel_env()]
    for env in envs:
        env.reset(seed=4)
    rng = np.random.default_rng(1)
    for _ in range(5):
        big = {a: rng.uniform(-5, 5, envs[0].action_space(a).shape) for a in envs[0].agents}
        clipped = {
            a: np.clip(v, envs[0].action_space(a).low, envs[0].action_space(a).high)
            for a, v in big.items()
        }
        o0, *_ = envs[0].step(big)
        o1, *_ = envs[1].step(clipped)
        for agent in o0:
            np.testing.assert_array_equal(o0[agent], o1[agent])
    for env in envs:
        env.close()


def test_integer_and_list_actions_are_accepted(parallel_env):
    parallel_env.reset(seed=0)
    actions = {
        agent: [0] * parallel_env.action_space(agent).shape[0] for agent in parallel_env.agents
    }
    parallel_env.step(actions)
    parallel_env.step({a: np.zeros(len(v), dtype=np.int64) for a, v in actions.items()})


def test_step_after_episode_end_raises(env_module):
    env = env_module.parallel_env(max_cycles=1)
    env.reset(seed=0)
    env.step(_valid_actions(env))
    assert env.agents == []
    with pytest.raises(RuntimeError, match="reset"):
        env.step({})
    env.close()


@pytest.mark.parametrize("argument", ["max_cycles", "frame_skip", "width"])
@pytest.mark.parametrize("value", [0, -3, 2.5, True, "10"])
def test_bad_common_arguments_raise(env_module, argument, value):
    with pytest.raises(ValueError, match=argument):
        env_module.parallel_env(**{argument: value})


def test_bad_render_mode_raises(env_module):
    with pytest.raises(ValueError, match="render_mode"):
        env_module.parallel_env(render_mode="ascii")


# --- Physics blow-up ----------------------------------------------------------------------------
def test_physics_blow_up_truncates_and_reset_recovers(parallel_env, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)  # MuJoCo appends its warning to MUJOCO_LOG.TXT in the cwd
    parallel_env.reset(seed=0)
    parallel_env.data.qvel[:] = 1e12
    with np.errstate(all="ignore"):
        _, rewards, terminations, truncations, infos = parallel_env.step(
            _valid_actions(parallel_env)
        )
    assert all(truncations.values())
    assert not any(terminations.values())
    assert all(info["physics_unstable"] for info in infos.values())
    assert all(r == 0.0 for r in rewards.values())
    assert parallel_env.agents == []
    observations, infos = parallel_env.reset(seed=0)
    assert all(np.isfinite(o).all() for o in observations.values())
    assert not any(info["physics_unstable"] for info in infos.values())
    _, _, _, truncations, infos = parallel_env.step(_valid_actions(parallel_env))
    assert not any(truncations.values())


# --- Rendering ----------------------------------------------------------------------------------
def test_rgb_array_render(env_module):
    env = env_module.parallel_env(render_mode="rgb_array", width=96, height=64)
    env.reset(seed=0)
    frame = env.render()
    assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8
    assert frame.shape == (64, 96, 3)
    assert frame.std() > 1.0, "rendered frame is blank"
    env.step(_valid_actions(env))
    assert env.render().shape == (64, 96, 3)
    env.close()


def test_render_without_mode_returns_none(parallel_env):
    parallel_env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert parallel_env.render() is None


def test_metadata(parallel_env):
    metadata = parallel_env.metadata
    assert metadata["name"] and metadata["is_parallelizable"] is True
    assert set(metadata["render_modes"]) == {"human", "rgb_array"}
    assert metadata["render_fps"] == round(1.0 / (parallel_env.model.opt.timestep * parallel_env.frame_skip))
    assert isinstance(parallel_env.model, mujoco.MjModel)
    assert isinstance(parallel_env.state_space, gymnasium.spaces.Box)


# --- actions that are not numpy arrays ----------------------------------------------------------
def _not_arrays(size: int):
    """Actions that are no array of ``size`` real numbers: ragged, strings, None, mappings, sets,
    object arrays, lists holding non-numbers."""
    numbers = st.lists(st.floats(-1, 1), min_size=size, max_size=size)
    return st.one_of(
        numbers.map(lambda v: [v[:-1], v]),
        numbers.map(lambda v: [*v[:-1], [v[-1], v[-1]]]),
        numbers.map(lambda v: [v[: size // 2], [*v[size // 2:], 0.0]]),
        st.text(max_size=size), st.none(), st.dictionaries(st.text(max_size=2), st.floats(), max_size=2),
        st.sets(st.integers(), max_size=size),
        numbers.map(lambda v: np.array(v, dtype=object)),
        numbers.map(lambda v: [*v[:-1], None]),
        numbers.map(lambda v: [*v[:-1], "0.5"]),
    )


@_bad_input_settings
@given(data=st.data())
def test_non_array_actions_raise_naming_the_agent_and_leave_state(parallel_env, data):
    parallel_env.reset(seed=0)
    parallel_env.step(_valid_actions(parallel_env))
    agent = data.draw(st.sampled_from(parallel_env.possible_agents))
    size = parallel_env.action_space(agent).shape[0]
    actions = _valid_actions(parallel_env)
    actions[agent] = data.draw(_not_arrays(size))
    before = _snapshot(parallel_env)
    with pytest.raises(ActionError, match=rf"^agent '{agent}': action"):
        parallel_env.step(actions)
    assert _snapshot(parallel_env) == before


def test_ragged_action_error_says_ragged_and_the_expected_shape(parallel_env):
    parallel_env.reset(seed=0)
    agent = parallel_env.possible_agents[0]
    shape = parallel_env.action_space(agent).shape
    actions = _valid_actions(parallel_env)
    actions[agent] = [[0.0] * (shape[0] - 1), [0.0] * shape[0]]
    pattern = rf"agent '{agent}'.*ragged.*expected an array of shape {re.escape(str(shape))}"
    with pytest.raises(ActionError, match=pattern):
        parallel_env.step(actions)


@pytest.mark.parametrize("kind", ["float32", "float64", "requires_grad", "bfloat16", "int64", "bool"])
def test_torch_tensor_actions_act_as_their_numpy_values(env_module, kind):
    """A tensor (also one that requires grad, or bfloat16) steps exactly as its numpy copy."""
    torch = pytest.importorskip("torch")
    envs = [env_module.parallel_env(), env_module.parallel_env()]
    for env in envs:
        env.reset(seed=5)
    rng = np.random.default_rng(0)
    for _ in range(3):
        values = random_actions(envs[0], rng)
        if kind in ("int64", "bool"):
            values = {a: (v > 0).astype(kind) for a, v in values.items()}
        dtype = {"float64": torch.float64, "bfloat16": torch.bfloat16, "int64": torch.int64,
                 "bool": torch.bool}.get(kind, torch.float32)
        tensors = {
            a: torch.tensor(v, dtype=dtype, requires_grad=kind == "requires_grad") for a, v in values.items()
        }
        if kind == "requires_grad":
            tensors = {a: t * 1.0 for a, t in tensors.items()}  # a non-leaf tensor in a graph
        arrays_ = {a: t.detach().float().numpy() if kind == "bfloat16" else t.detach().numpy()
                   for a, t in tensors.items()}
        from_tensors, *_ = envs[0].step(tensors)
        from_arrays, *_ = envs[1].step(arrays_)
        for agent in from_tensors:
            assert from_tensors[agent].tobytes() == from_arrays[agent].tobytes()
    for env in envs:
        env.close()


def test_torch_tensor_with_a_bad_value_is_refused_naming_the_agent(parallel_env):
    torch = pytest.importorskip("torch")
    parallel_env.reset(seed=0)
    agent = parallel_env.possible_agents[-1]
    shape = parallel_env.action_space(agent).shape
    for bad, pattern in [
        (torch.full(shape, float("nan"), requires_grad=True), "non-finite"),
        (torch.zeros(shape, dtype=torch.complex64), "dtype"),
        (torch.zeros((shape[0] + 1,)), "shape"),
        (torch.zeros(shape, device="meta"), "cannot be made an array"),
    ]:
        actions = _valid_actions(parallel_env)
        actions[agent] = bad
        before = _snapshot(parallel_env)
        with pytest.raises(ActionError, match=rf"agent '{agent}'.*{pattern}"):
            parallel_env.step(actions)
        assert _snapshot(parallel_env) == before
