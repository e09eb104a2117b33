"""The speed and stop probes of `primitives.probes` (``python -m primitives.evaluate --speed --stop``)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from coopskill_envs.core.robot_spec import WORLD_FRAME
from coopskill_envs.robots.fetch import FETCH_ACTION_DIM, FETCH_PROPRIOCEPTION_SIZE
from coopskill_envs.robots.object_features import OBJECT_FEATURES_SIZE, OBJECT_OBSERVATION
from primitives import evaluate, probes
from primitives.config import TrainConfig
from primitives.train import Trainer


@pytest.fixture(scope="module")
def ball_arm_policy(tmp_path_factory):
    """A one-epoch object-aware arm run of metra_speed: its policy file (with phi)."""
    folder = tmp_path_factory.mktemp("ball_arm")
    config = TrainConfig(robot="arm", algo="metra_speed", observe_object=True, skill_input="box",
                         num_envs=2, max_cycles=16, epochs=1, updates_per_epoch=2, batch_size=16,
                         hidden_size=16, skill_hidden_size=16, buffer_size=500, eval_freq=0)
    Trainer(config, run_dir=folder / "run").run(progress=False)
    return folder / "run" / "policy.pt"


class SkillOnlyArm:
    """A stand-in object-aware arm primitive whose action is tanh(W z): z = 0 is zero action."""

    robot, skill_dim, action_size, frame = "arm", 2, FETCH_ACTION_DIM, WORLD_FRAME
    obs_size = FETCH_PROPRIOCEPTION_SIZE + OBJECT_FEATURES_SIZE
    observation = OBJECT_OBSERVATION
    observes_object = True

    def __init__(self) -> None:
        self.weights = np.random.default_rng(0).normal(0.0, 3.0, (2, FETCH_ACTION_DIM))

    def __call__(self, observation, z):
        assert np.shape(observation) == (self.obs_size,)
        return np.tanh(np.asarray(z) @ self.weights).astype(np.float32)


def test_line_fit_gives_slope_intercept_and_r2():
    x = np.array([0.0, 0.0, 0.5, 0.5, 1.0, 1.0])
    fit = probes.line_fit(x, 0.9 * x + 0.1)
    assert fit["slope"] == pytest.approx(0.9) and fit["intercept"] == pytest.approx(0.1)
    assert fit["r2"] == pytest.approx(1.0)
    noisy = probes.line_fit(x, 0.9 * x + np.array([0.0, 0.2, 0.0, 0.2, 0.0, 0.2]))
    assert noisy["r2"] < 0.95


def test_probe_skills_spread_directions_at_each_length():
    skills = probes.probe_skills(4, (0.0, 0.5, 1.0), 2)
    assert skills.shape == (12, 2)
    np.testing.assert_allclose(np.linalg.norm(skills, axis=1), np.repeat([0.0, 0.5, 1.0], 4), atol=1e-7)
    np.testing.assert_allclose(skills[8:], [[1, 0], [0, 1], [-1, 0], [0, -1]], atol=1e-7)


def test_stop_probe_compares_z_zero_with_zero_actions_from_the_same_states():
    # The stand-in's z = 0 is exactly zero action, so both branches must count alike: they would
    # not if they started from different states.
    figures = probes.stop_figures(SkillOnlyArm(), task_name="two_manipulator_bar_push_v2",
                                  interval=5, cases=3, seed=0)
    assert figures["cases"] == 3
    for k in ("1", "2"):
        counts = figures["at_rest_after_intervals"][k]
        assert counts["skill_zero"] == counts["zero_actions"]
    with pytest.raises(ValueError, match="rest rule"):
        probes.stop_figures(SkillOnlyArm(), task_name="two_manipulator_bar_push_v1", interval=5, cases=1)


def test_evaluate_reports_the_speed_and_stop_figures(ball_arm_policy, tmp_path):
    out = tmp_path / "figures.json"
    evaluate.main(["--robot", "arm", "--primitives", str(ball_arm_policy), "--episodes", "2",
                   "--max-cycles", "6", "--speed", "--speed-start-seeds", "1", "--stop",
                   "--stop-cases", "2", "--json", str(out)])
    figures = json.loads(out.read_text())
    assert 0 <= figures["directions_reached_of_8"] <= 8  # the box's, with the object in view
    speed = figures["speed"]
    assert set(speed["travel_m"]) == {"0", "0.5", "1"} == set(speed["dphi_norm_per_length"])
    assert set(speed["travel_share_of_full"]) == set(speed["travel_m"])  # NaN where nothing moved
    assert set(speed["dphi_fit"]) == {"slope", "intercept", "r2"}
    assert figures["stop"]["task"] == "two_manipulator_bar_push_v2" and figures["stop"]["cases"] == 2


def test_speed_probe_measures_dphi_with_the_files_phi(ball_arm_policy):
    import primitives
    from primitives.robots import robot_spec
    from primitives.rollout import make_env

    policy = primitives.load(ball_arm_policy)
    spec = robot_spec("arm")
    envs = [make_env(spec, policy.skill_input, True) for _ in range(2)]
    figures = probes.speed_figures(policy, envs, coverage_key=spec.coverage_for(True)[0], steps=4,
                                   directions=2, start_seeds=1, lengths=(0.0, 1.0))
    # The same rollouts by hand: one per direction and length, from the probe's start seed.
    seed = int(np.random.default_rng(1).integers(0, 2**31, 1)[0])
    speeds = {}
    for z in probes.probe_skills(2, (0.0, 1.0), 2):
        env = envs[0]
        obs, info = env.reset(seed=seed)
        inputs = [info["skill_input"]]
        for _ in range(4):
            obs, *_, info = env.step(policy(obs, z))
            inputs.append(info["skill_input"])
        phi = policy.phi(np.array(inputs))
        speeds.setdefault(f"{np.linalg.norm(z):g}", []).append(
            np.linalg.norm(np.diff(phi, axis=0), axis=1).mean())
    for length, values in speeds.items():
        assert figures["dphi_norm_per_length"][length] == pytest.approx(np.mean(values), rel=1e-5)
