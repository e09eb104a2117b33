"""A refused ``reset`` changes nothing; every registered task, fuzzed with bad seeds and options.

Each example runs a twin pair of envs through the same seeded steps, sends one a bad ``reset``,
checks that it raises one of the project's reset errors and that a digest of everything the env
holds (`MjData`, the model's goal markers, agents, cycle count, RNG state, task attributes) is
unchanged, and then checks that both envs step on bit for bit, the refused one still in its old
episode.
"""

from __future__ import annotations

import hashlib
import math
from types import MappingProxyType

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import array_shapes, arrays

import coopskill_envs
from coopskill_envs.core import ResetError, ResetOptionError, ResetOptionTypeError, ResetTypeError
from coopskill_envs.cross_cpu import random_actions
from coopskill_envs.tasks.bar import BarPushEnv

pytestmark = pytest.mark.filterwarnings("ignore:.*infinity.*:UserWarning")

_SCALARS = (int, float, bool, str, type(None), np.generic)


def _plain(value) -> bool:
    """Numbers, strings and arrays, also nested in lists and tuples (not objects whose repr is an id)."""
    if isinstance(value, (list, tuple)):
        return all(_plain(item) for item in value)
    return isinstance(value, (*_SCALARS, np.ndarray))


def state_digest(env) -> str:
    """SHA-256 of the simulation state, the model's goal markers and every plain env attribute."""
    digest = hashlib.sha256()
    data, model = env.data, env.model
    for array in (
        data.qpos, data.qvel, data.act, data.ctrl, data.qacc, data.qacc_warmstart, data.mocap_pos,
        data.mocap_quat, data.xfrc_applied, data.sensordata, data.history, data.warning.number,
        data.warning.lastinfo, model.site_pos, model.site_quat, model.geom_pos, model.body_pos,
    ):
        digest.update(np.ascontiguousarray(array).tobytes())
    digest.update(np.float64(data.time).tobytes())
    digest.update(repr(env.np_random.bit_generator.state).encode())
    for name, value in sorted(vars(env).items()):
        if isinstance(value, np.ndarray):
            digest.update(name.encode() + value.tobytes())
        elif _plain(value):
            digest.update(f"{name}={value!r}".encode())
    return digest.hexdigest()


# --- bad values for a known key of shape `shape` ---------------------------------------------
_finite = st.floats(-3.0, 3.0, allow_nan=False)


def _valid_like(shape):
    return arrays(np.float64, shape, elements=_finite)


def _bad_values(shape):
    n = int(np.prod(shape))
    valid = _valid_like(shape)
    wrong_shape = array_shapes(min_dims=0, max_dims=3, max_side=4).filter(lambda s: s != shape).flatmap(
        lambda s: arrays(np.float64, s, elements=_finite)
    )
    bad_number = st.sampled_from([np.nan, np.inf, -np.inf, 1e300])
    non_finite = st.tuples(valid, st.integers(0, n - 1), bad_number).map(lambda t: _with_flat(*t))
    as_lists = valid.map(lambda a: a.tolist())
    ragged = as_lists.map(_ragged)
    complex_values = valid.map(lambda a: a.astype(np.complex128) + 1j)
    odd_types = st.one_of(
        st.text(max_size=5), st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
        st.none(), st.booleans(), st.just(object()), st.just(set(range(n))),
        st.builds(lambda: np.zeros(shape, dtype=object)), st.builds(lambda: np.ones(shape, dtype=bool)),
        as_lists.map(lambda lst: _replace_first_number(lst, "1.0")),
        as_lists.map(lambda lst: _replace_first_number(lst, True)),
        as_lists.map(lambda lst: _replace_first_number(lst, 1 + 2j)),
    )
    return st.one_of(wrong_shape, non_finite, ragged, complex_values, odd_types)


def _with_flat(array, index, value):
    array = array.copy()
    array.flat[index] = value
    return array


def _ragged(nested):
    if isinstance(nested[0], list):
        return [nested[0], nested[1][:-1], *nested[2:]]
    return [nested[0], [nested[1], nested[1]], *nested[2:]]


def _replace_first_number(nested, value):
    nested = list(nested)
    if isinstance(nested[0], list):
        nested[0] = _replace_first_number(nested[0], value)
    else:
        nested[0] = value
    return nested


def _outside(env):
    """Option values of the right shape and type but outside the arena or starting solved."""
    if isinstance(env, BarPushEnv):
        far = st.tuples(st.floats(10.0, 1e6), st.floats(0.0, 2 * math.pi), st.floats(-1.0, 1.0)).map(
            lambda t: (t[0] * math.cos(t[1]), t[0] * math.sin(t[1]), t[2])
        )
        turned = st.floats(2 * math.pi + 0.01, 1e3).map(lambda h: (*env.bar_start[:2], h))
        near = st.tuples(
            st.floats(-0.7, 0.7), st.floats(0.0, 2 * math.pi), st.floats(-1.0, 1.0),
            st.sampled_from([0.0, math.pi]),
        ).map(lambda t: (
            env.bar_start[0] + t[0] * env.position_tolerance * math.cos(t[1]),
            env.bar_start[1] + t[0] * env.position_tolerance * math.sin(t[1]),
            env.bar_start[2] + t[2] * env.heading_tolerance + t[3],
        ))
        cases = [
            far.map(lambda pose: {"goal": pose}), far.map(lambda pose: {"bar": pose}),
            turned.map(lambda pose: {"goal": pose}), near.map(lambda pose: {"goal": pose}),
        ]
        keep_out = env._start_keep_out()
        if keep_out:  # a bar on a robot's start
            cases.append(st.tuples(st.sampled_from(keep_out), st.floats(-0.3, 0.3), st.floats(-1.0, 1.0)).map(
                lambda t: {"bar": (t[0][0][0] + t[1], t[0][0][1], t[2])}
            ))
        return st.one_of(cases)
    far = st.tuples(st.floats(env.arena_radius * 1.001, 1e9), st.floats(0.0, 2 * math.pi)).map(
        lambda t: [[t[0] * math.cos(t[1]), t[0] * math.sin(t[1])], [0.0, 3.0]]
    )
    on_start = st.tuples(_valid_like((2, 2)), st.booleans()).map(
        lambda t: (env.start_positions[::-1] if t[1] else env.start_positions)
        + 0.1 * env.goal_tolerance * t[0]
    )
    return st.one_of(far, on_start).map(lambda goals: {"goals": goals})


def _keys(env):
    return ("goal", "bar") if isinstance(env, BarPushEnv) else ("goals",)


def _shape(key):
    return (2, 2) if key == "goals" else (3,)


non_mappings = st.one_of(
    st.text(max_size=6), st.integers(), st.floats(), st.lists(st.integers(), max_size=3),
    st.sets(st.integers(), max_size=3), st.tuples(st.text(max_size=3), st.integers()),
    st.builds(lambda: np.zeros(3)), st.just(object()), st.just(b"goals"),
)
bad_seeds = st.one_of(
    st.integers(max_value=-1), st.booleans(), st.floats(), st.text(max_size=4),
    st.builds(lambda: np.float64(1.0)), st.just([1]),
)


@st.composite
def bad_resets(draw, env):
    """``(seed, options)`` of which exactly one thing is bad; a valid seed rides along with bad
    options so that a refused reset is also shown not to reseed."""
    kind = draw(st.sampled_from(["seed", "not_a_mapping", "unknown_key", "value", "outside"]))
    if kind == "seed":
        return ResetError, draw(bad_seeds), draw(st.sampled_from([None, {}]))
    seed = draw(st.one_of(st.none(), st.integers(0, 2**40)))
    if kind == "not_a_mapping":
        return ResetTypeError, seed, draw(non_mappings)
    if kind == "outside":
        return ResetOptionError, seed, draw(_outside(env))
    if kind == "unknown_key":
        # A typo of a known key, or any other key, beside a valid known one or alone.
        unknown = draw(st.one_of(st.sampled_from([key[:-1] or "x" for key in _keys(env)]
                                                 + [key + "s" for key in _keys(env)]),
                                 st.text(max_size=6), st.integers()))
        return ResetOptionError, seed, {unknown: object()}
    key = draw(st.sampled_from(_keys(env)))
    return ResetOptionError, seed, {key: draw(_bad_values(_shape(key)))}


@pytest.fixture(params=coopskill_envs.list_envs())
def twins(request):
    module = coopskill_envs.load_env_module(request.param)
    envs = module.parallel_env(), module.parallel_env()
    yield envs
    for env in envs:
        env.close()


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_refused_reset_changes_nothing(twins, data):
    env, twin = twins
    seed = data.draw(st.integers(0, 1000), label="episode seed")
    steps = data.draw(st.integers(0, 4), label="steps before")
    rng, twin_rng = np.random.default_rng(seed), np.random.default_rng(seed)
    for e in twins:
        e.reset(seed=seed)
    for _ in range(steps):
        env.step(random_actions(env, rng))
        twin.step(random_actions(twin, twin_rng))
    before = state_digest(env)
    assert before == state_digest(twin)

    error, bad_seed, bad_options = data.draw(bad_resets(env), label="bad reset")
    with pytest.raises(error) as raised:
        env.reset(seed=bad_seed, options=bad_options)
    message = str(raised.value)
    assert "seed" in message or "options" in message
    if isinstance(bad_options, dict) and not isinstance(raised.value, TypeError):
        assert "expected" in message and "got" in message
    assert state_digest(env) == before

    # The old episode goes on, the same as in the twin that never saw the bad reset.
    observations, rewards, *_, infos = env.step(random_actions(env, rng))
    twin_observations, twin_rewards, *_, twin_infos = twin.step(random_actions(twin, twin_rng))
    for agent in env.possible_agents:
        assert observations[agent].tobytes() == twin_observations[agent].tobytes()
        assert infos[agent]["cycle"] == steps + 1
    assert rewards == twin_rewards
    # The RNG stream was not reseeded: an unseeded reset draws the same episode in both.
    observations, _ = env.reset()
    twin_observations, _ = twin.reset()
    for agent in env.possible_agents:
        assert observations[agent].tobytes() == twin_observations[agent].tobytes()


# --- the messages and classes of the cases in issue 14 -----------------------------------------
@pytest.mark.parametrize(("options", "error", "pattern"), [
    ("goals", ResetTypeError, r"options=\.\.\.\): expected None or a mapping.*'goals' \(str\)"),
    (5, ResetTypeError, r"expected None or a mapping.*got 5 \(int\)"),
    (np.zeros(3), ResetTypeError, r"expected None or a mapping.*array of shape \(3,\)"),
    ([1], ResetTypeError, r"got \[1\] \(list\)"),
    ({"x"}, ResetTypeError, r"got \{'x'\} \(set\)"),
    ({"goals": "abc"}, ResetOptionTypeError, r"options\['goals'\]: expected a \(2, 2\) array.*got 'abc'"),
    ({"goals": {"x": 1.0}}, ResetOptionTypeError, r"options\['goals'\].*got \{'x': 1\.0\} \(dict\)"),
    ({"goals": [[1 + 1j, 2.0], [3.0, 3.0]]}, ResetOptionTypeError, r"options\['goals'\].*1\+1j"),
    ({"goals": [[1e300, 0.0], [0.0, 3.0]]}, ResetOptionError, r"within arena_radius 5 m.*1e\+300"),
    ({"goals": [[1.0, 2.0], [3.0]]}, ResetOptionError, r"options\['goals'\]: expected a \(2, 2\) array"),
    ({"goals": [[np.nan, 2.0], [3.0, 3.0]]}, ResetOptionError, r"finite.*nan"),
])
def test_reach_reset_errors_name_key_expected_and_given(options, error, pattern):
    env = coopskill_envs.two_ant_reach_v0.parallel_env()
    with pytest.raises(error, match=pattern):
        env.reset(seed=0, options=options)
    env.close()


@pytest.mark.parametrize("swap", [False, True])
def test_goals_on_the_start_are_refused(swap):
    env = coopskill_envs.two_ant_reach_v0.parallel_env()
    starts = env.start_positions[::-1] if swap else env.start_positions
    with pytest.raises(ResetOptionError, match=r"options\['goals'\].*would start solved"):
        env.reset(seed=0, options={"goals": starts.copy()})
    # Just beyond the widest reach of the reset noise is accepted, and does not start solved.
    reach = env.goal_tolerance + math.sqrt(2.0) * env.robots[0].reset_noise_scale
    goals = starts + [[0.0, reach + 1e-6], [0.0, 0.0]]
    for seed in range(20):
        _, infos = env.reset(seed=seed, options={"goals": goals})
        assert not infos["ant_0"]["is_success"]
    env.close()


@pytest.mark.parametrize("name", ["two_ant_bar_push_v2", "two_manipulator_bar_push_v2"])
def test_bar_goal_on_the_start_is_refused_and_region_kept(name):
    env = coopskill_envs.load_env_module(name).parallel_env()
    with pytest.raises(ResetOptionError, match=r"options\['goal'\].*would start solved"):
        env.reset(seed=0, options={"goal": env.bar_start + [0.0, 0.0, math.pi]})
    bar = env.bar_start + [0.01, 0.0, 0.0]
    with pytest.raises(ResetOptionError, match=r"options\['goal'\].*options\['bar'\].*would start solved"):
        env.reset(seed=0, options={"bar": bar, "goal": bar})
    with pytest.raises(ResetOptionError, match=r"options\['bar'\].*whole bar.*corners"):
        env.reset(seed=0, options={"bar": env.bar_start + [100.0, 0.0, 0.0]})
    for xy, _ in env._start_keep_out():
        with pytest.raises(ResetOptionError, match=r"options\['bar'\].*from each robot's start"):
            env.reset(seed=0, options={"bar": (*xy, 0.0)})
    # Every pose the task draws itself lies in the region that given poses must keep to.
    for seed in range(30):
        env.reset(seed=seed)
        assert env.pose_region.contains(env.footprint(env.bar_pose()))
        assert env.pose_region.contains(env.footprint(env.goal_pose))
        for xy, clearance in env._start_keep_out():
            assert env.footprint_distance(env.bar_pose(), xy) >= clearance
        start, goal = env.bar_pose(), env.goal_pose.copy()
        env.reset(seed=seed, options={"bar": start, "goal": goal})
        np.testing.assert_allclose(env.bar_pose(), start, atol=1e-9)
    env.close()


def test_options_accept_any_mapping(parallel_env):
    parallel_env.reset(seed=3)
    first = parallel_env.state()
    parallel_env.reset(seed=3, options=MappingProxyType({}))
    np.testing.assert_array_equal(parallel_env.state(), first)


def test_pettingzoos_probe_of_the_options_argument_is_accepted(parallel_env):
    """PettingZoo's api_test and parallel_api_test call ``reset(seed=0, options={"options": 1})`` to
    see that ``reset`` takes ``options``: that one key is accepted and ignored."""
    parallel_env.reset(seed=3)
    first = parallel_env.state()
    parallel_env.reset(seed=3, options={"options": 1})
    np.testing.assert_array_equal(parallel_env.state(), first)


def test_an_unknown_option_key_is_refused_and_the_known_keys_listed(parallel_env):
    """A typo (``goals`` for ``goal``, ``goal`` for ``goals``) used to be ignored, and the episode
    silently drew a random goal; it is refused, naming the key and every key the task takes."""
    parallel_env.reset(seed=3)
    before = parallel_env.state()
    known = sorted(parallel_env.reset_option_keys)
    assert known == sorted(_keys(parallel_env))
    for typo in ({"goal": "goals", "goals": "goal"}[key] for key in known if key in ("goal", "goals")):
        with pytest.raises(ResetOptionError, match=rf"unknown key '{typo}'") as error:
            parallel_env.reset(seed=4, options={typo: np.zeros(3)})
        assert all(repr(key) in str(error.value) for key in known), str(error.value)
        np.testing.assert_array_equal(parallel_env.state(), before)


def test_numpy_integer_seed_is_the_same_seed(parallel_env):
    parallel_env.reset(seed=11)
    first = parallel_env.state()
    parallel_env.reset(seed=np.int64(11))
    np.testing.assert_array_equal(parallel_env.state(), first)


def test_torch_goals_are_accepted():
    torch = pytest.importorskip("torch")
    env = coopskill_envs.two_ant_reach_v0.parallel_env()
    goals = torch.tensor([[2.0, 2.0], [-2.0, -2.0]], requires_grad=True)
    env.reset(seed=0, options={"goals": goals})
    np.testing.assert_array_equal(env.goals, goals.detach().numpy())
    env.close()
