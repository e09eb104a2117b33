"""The skill trainer (objective terms, update, checkpoints, CLI errors) and the shipped primitives."""

from __future__ import annotations

import json
import math
from pathlib import Path

import gymnasium
import numpy as np
import pytest
import torch

import primitives
from primitives import checkpoint, objectives
from primitives.agent import STAT_NAMES, SkillAgent
from primitives.config import TrainConfig
from primitives.robots import robot_spec
from primitives.rollout import make_env
from primitives.train import CheckpointError, Trainer, load_checkpoint, main


def tiny_config(tmp_path, **overrides) -> TrainConfig:
    values = {"num_envs": 2, "max_cycles": 16, "epochs": 3, "updates_per_epoch": 4,
              "batch_size": 16, "hidden_size": 16, "skill_hidden_size": 16, "buffer_size": 500,
              "checkpoint_every": 32, "eval_freq": 0, "threads": 1, "out": str(tmp_path / "runs")}
    values.update(overrides)
    return TrainConfig(**values)


# --- objective terms --------------------------------------------------------------------------
def test_metra_reward_and_penalty():
    dphi = torch.tensor([[0.6, 0.8], [0.0, 0.1], [2.0, 0.0]])
    z = torch.tensor([[1.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    torch.testing.assert_close(objectives.metra_reward(dphi, z), torch.tensor([0.6, 0.1, 2.0]))
    # ||dphi||^2 = 1 (on the boundary), 0.01 (inside: capped at the slack), 4 (violated: -3).
    penalty = objectives.temporal_distance_penalty(dphi, slack=1e-3)
    torch.testing.assert_close(penalty, torch.tensor([0.0, 1e-3, -3.0]))


def test_dual_lambda_rises_when_the_constraint_is_violated():
    log_lambda = torch.tensor(0.0, requires_grad=True)
    objectives.dual_lambda_loss(log_lambda, torch.tensor([-3.0, 0.0])).backward()
    assert log_lambda.grad < 0  # gradient descent increases lambda


@pytest.mark.parametrize("dim", [2, 3])
def test_vmf_density_integrates_to_one(dim):
    rng = np.random.default_rng(0)
    z = torch.from_numpy(objectives.sample_skills(rng, 200_000, dim))
    mu = torch.zeros(1, dim)
    mu[0, 0] = 1.0
    log_q = objectives.vmf_log_prob(mu, z, kappa=4.0)
    # E_uniform[q / p] = 1 for a density q on the sphere.
    estimate = (log_q + objectives.log_sphere_area(dim)).exp().mean().item()
    assert estimate == pytest.approx(1.0, rel=0.03)
    assert objectives.log_sphere_area(2) == pytest.approx(math.log(2 * math.pi))


def test_skills_are_unit_vectors():
    z = objectives.sample_skills(np.random.default_rng(0), 100, 3)
    np.testing.assert_allclose(np.linalg.norm(z, axis=1), 1.0, rtol=1e-6)


# --- the update -------------------------------------------------------------------------------
@pytest.mark.parametrize("algo", ["metra", "metra_diayn", "diayn", "metra_speed"])
def test_update_changes_every_network(algo, tmp_path):
    cfg = tiny_config(tmp_path, algo=algo)
    generator = torch.Generator().manual_seed(0)
    agent = SkillAgent(cfg, obs_size=5, action_size=3, skill_input_size=2, generator=generator)
    before = {k: v.clone() for k, v in agent.state_dict().items()}
    batch = (torch.randn(16, 5), torch.rand(16, 3) * 2 - 1, torch.randn(16, 5), torch.randn(16, 2),
             torch.randn(16, 2), torch.from_numpy(objectives.sample_skills(np.random.default_rng(0), 16, 2)),
             (torch.rand(16, 1) < 0.2).float())
    stats = agent.update(batch)
    assert stats.shape == (len(STAT_NAMES),) and torch.isfinite(stats).all()
    assert not stats.requires_grad
    changed = {k.split(".")[0] for k, v in agent.state_dict().items() if not torch.equal(v, before[k])}
    expected = {"policy", "critic", "target_critic", "log_alpha"}
    expected |= {"phi", "log_dual_lambda"} if algo != "diayn" else set()
    expected |= {"discriminator"} if algo in ("diayn", "metra_diayn") else set()
    assert changed == expected


def test_actor_loss_does_not_train_the_critic(tmp_path):
    """With the critic loss removed, one update must leave the critics' weights untouched."""
    cfg = tiny_config(tmp_path)
    agent = SkillAgent(cfg, obs_size=5, action_size=3, skill_input_size=2,
                       generator=torch.Generator().manual_seed(0))
    x = torch.cat((torch.randn(8, 5), torch.zeros(8, 2)), 1)
    new_action, _ = agent.policy.sample(x, agent.generator)
    q = agent.critic(torch.cat((x, new_action), 1), detach=True)
    q.sum().backward()
    assert all(p.grad is None for p in agent.critic.parameters())
    assert all(p.grad is not None for p in agent.policy.parameters())


# --- the training loop and checkpoints --------------------------------------------------------
def test_resume_continues_exactly(tmp_path):
    straight = Trainer(tiny_config(tmp_path / "a"))
    straight.run(progress=False)

    first = Trainer(tiny_config(tmp_path / "b", epochs=2))
    first.run(progress=False)
    resumed = Trainer.from_checkpoint(first.run_dir / "checkpoint.pt", epochs=3)
    assert resumed.epoch == 2
    resumed.run(progress=False)

    assert resumed.env_steps == straight.env_steps and resumed.updates == straight.updates
    for key, value in straight.agent.state_dict().items():
        torch.testing.assert_close(resumed.agent.state_dict()[key], value, rtol=0, atol=0, msg=key)
    torch.testing.assert_close(resumed.replay.storage, straight.replay.storage, rtol=0, atol=0)


def test_checkpoint_round_trip_and_policy_file(tmp_path):
    trainer = Trainer(tiny_config(tmp_path, epochs=1))
    trainer.run(progress=False)
    state = load_checkpoint(trainer.run_dir / "checkpoint.pt")
    assert state["epoch"] == 1 and state["config"]["robot"] == "ant"
    assert not list(trainer.run_dir.glob(".*tmp*")), "temporary checkpoint file left behind"
    policy = primitives.load(trainer.run_dir / "policy.pt")
    obs = np.zeros(27)
    assert policy(obs, np.array([1.0, 0.0])).shape == (8,)
    batch = policy(np.zeros((5, 27)), objectives.sample_skills(np.random.default_rng(0), 5, 2))
    assert batch.shape == (5, 8) and np.all(np.abs(batch) <= 1)
    np.testing.assert_allclose(policy(np.zeros((5, 27)), np.array([1.0, 0.0]))[0],
                               policy(obs, np.array([1.0, 0.0])), rtol=1e-6)
    with pytest.raises(ValueError, match=r"observation has shape \(26,\)"):
        policy(np.zeros(26), np.array([1.0, 0.0]))
    with pytest.raises(ValueError, match=r"z has shape \(3,\)"):
        policy(obs, np.zeros(3))
    with pytest.raises(CheckpointError, match="not a primitives-policy"):
        primitives.load(trainer.run_dir / "checkpoint.pt")
    with pytest.raises(CheckpointError, match="not a primitives-checkpoint"):
        load_checkpoint(trainer.run_dir / "policy.pt")


def test_corrupt_and_missing_checkpoints(tmp_path):
    bad = tmp_path / "checkpoint.pt"
    bad.write_bytes(b"not a torch file")
    with pytest.raises(ValueError, match="corrupt"):
        Trainer.from_checkpoint(bad)
    with pytest.raises(ValueError, match="does not exist"):
        Trainer.from_checkpoint(tmp_path / "nope.pt")
    with pytest.raises(ValueError, match="no primitive shipped for 'dog'"):
        primitives.load("dog")


def test_stale_temp_files_are_removed_on_start_and_on_resume(tmp_path):
    """What a kill -9 mid-save leaves (``.checkpoint.pt.tmp<pid>`` from the writer before, and the
    current ``.<name>.tmp-<pid>-<random>``) is removed; nothing else in the run dir is touched."""
    run_dir = Path(tiny_config(tmp_path).resolved_run_dir())
    run_dir.mkdir(parents=True)
    stale = [".checkpoint.pt.tmp31337", ".policy.pt.tmp-31337-a1b2c3d4"]
    keep = [".notes.tmp-1-00000000", "notes.txt"]
    for name in stale + keep:
        (run_dir / name).write_bytes(b"\0" * 1024)
    first = Trainer(tiny_config(tmp_path, epochs=1, updates_per_epoch=0))
    first.run(progress=False)
    left = {p.name for p in run_dir.iterdir()}
    assert not left & set(stale) and set(keep) <= left

    (run_dir / ".checkpoint.pt.tmp-4242-deadbeef").write_bytes(b"PK\3\4 half a checkpoint")
    assert load_checkpoint(run_dir / "checkpoint.pt")["epoch"] == 1, "the real checkpoint was touched"
    main(["--resume", str(run_dir), "--epochs", "2", "--no-progress"])
    assert not (run_dir / ".checkpoint.pt.tmp-4242-deadbeef").exists()
    assert load_checkpoint(run_dir / "checkpoint.pt")["epoch"] == 2
    assert primitives.load(run_dir / "policy.pt").trained["epochs"] == 2
    assert set(keep) <= {p.name for p in run_dir.iterdir()}


def test_a_checkpoint_with_a_changed_tensor_or_a_wrong_shape_is_refused(tmp_path):
    trainer = Trainer(tiny_config(tmp_path, epochs=1))
    trainer.run(progress=False)
    path = trainer.run_dir / "checkpoint.pt"
    state = torch.load(path, weights_only=True)
    edited = {**state, "replay": {**state["replay"], "storage": state["replay"]["storage"].clone()}}
    edited["replay"]["storage"][3, 2] += 1.0  # one transition, the zip re-written whole
    torch.save(edited, path)
    with pytest.raises(CheckpointError, match="checkpoint.pt: checksum mismatch"):
        Trainer.from_checkpoint(path)
    wide = {**state, "agent": {**state["agent"], "phi.weights.0": torch.zeros(2, 32)}}
    checkpoint.save(wide, path)  # a valid checksum: only the shape is wrong
    with pytest.raises(CheckpointError, match=r"checkpoint.pt: does not fit the config it records: agent "
                                              r"parameter 'phi.weights.0' has shape \(2, 32\), the "
                                              r"network expects \(2, 16\)"):
        Trainer.from_checkpoint(path)


@pytest.mark.parametrize("argv, message", [
    (["--robot", "dog"], "robot must be one of"),
    (["--algo", "lsd"], "algo must be one of"),
    (["--skill-dim", "1"], "skill_dim must be an integer >= 2"),
    (["--gamma", "1.0"], r"gamma must be in \[0, 1\)"),
    (["--robot", "arm", "--start-heading", "1.0"], "arm's skill env does not take it"),
    (["--object-friction", "0.1"], "object_friction needs observe_object"),
    (["--observe-object", "--object-bearing-range", "1", "0"], "low <= high"),
])
def test_cli_rejects_bad_values(argv, message):
    with pytest.raises(ValueError, match=message):
        main(argv)


def test_cli_help(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    assert "--algo" in out and "--resume" in out and "unit sphere" in out


def test_resume_refuses_other_changes(tmp_path):
    trainer = Trainer(tiny_config(tmp_path, epochs=1))
    trainer.run(progress=False)
    with pytest.raises(ValueError, match="only 'epochs'"):
        Trainer.from_checkpoint(trainer.run_dir / "checkpoint.pt", lr=1.0)


def test_skill_switching_gives_fresh_skills_inside_an_episode(tmp_path):
    trainer = Trainer(tiny_config(tmp_path, epochs=1, updates_per_epoch=0, skill_switch_every=4))
    trainer.collect()
    z = trainer.replay.storage[: trainer.replay.size, -3:-1].reshape(16, 2, 2)  # (step, env, dim)
    torch.testing.assert_close(z[0:4], z[0:1].expand(4, 2, 2))
    assert not torch.allclose(z[3], z[4]), "the skill did not change at the switch"
    assert len(torch.unique(z[:, 0], dim=0)) == 4
    torch.testing.assert_close(z.norm(dim=-1), torch.ones(16, 2))
    with pytest.raises(ValueError, match="skill_switch_every must be an integer >= 0"):
        tiny_config(tmp_path, skill_switch_every=-1).validate()


def test_a_ball_objective_trains_on_skills_of_the_ball_and_its_policy_file_says_so(tmp_path):
    trainer = Trainer(tiny_config(tmp_path, algo="metra_speed", epochs=1, skill_switch_every=2,
                                  skill_zero_share=0.3))
    trainer.run(progress=False)
    z = trainer.replay.storage[: trainer.replay.size, -3:-1].reshape(16, 2, 2)  # (step, env, dim)
    length = z.norm(dim=-1)
    assert (length <= 1.0).all() and (length < 0.99).any()
    assert (length == 0.0).any() and (length > 0.0).any()  # 16 draws at a share of 0.3
    policy = primitives.load(trainer.run_dir / "policy.pt")
    assert (policy.algo, policy.skill_space, policy.has_phi) == ("metra_speed", "ball", True)
    # The file's phi is the run's: the probes measure the speed in the phi the skills learnt.
    s_in = torch.randn(5, trainer.skill_input_size)
    np.testing.assert_allclose(policy.phi(s_in.numpy()), trainer.agent.phi(s_in).detach().numpy(),
                               rtol=1e-6)
    # Files of the sphere hold no phi; those written before the record are of the sphere.
    sphere = Trainer(tiny_config(tmp_path / "sphere", epochs=1))
    sphere.run(progress=False)
    old = primitives.load(sphere.run_dir / "policy.pt")
    assert (old.skill_space, old.has_phi) == ("sphere", False)
    assert primitives.load("arm_object").skill_space == "sphere"
    with pytest.raises(ValueError, match="holds no phi"):
        old.phi(np.zeros((1, 2)))


def test_flips_end_the_episode_as_terminal_transitions(tmp_path):
    trainer = Trainer(tiny_config(tmp_path, epochs=1, updates_per_epoch=0, terminate_on_flip=True))
    env = trainer.envs[0]
    real_step, calls = env.step, []

    def step_that_flips_at_the_fifth_call(action):
        observation, reward, terminated, truncated, info = real_step(action)
        calls.append(observation)
        return observation, reward, terminated, truncated, {**info, "flipped": len(calls) == 5}

    env.step = step_that_flips_at_the_fifth_call
    trainer.collect()
    rows = trainer.replay.storage[: trainer.replay.size].reshape(16, 2, -1)  # (step, env, row)
    done = rows[..., -1]
    assert done[:, 0].tolist() == [0.0] * 4 + [1.0] + [0.0] * 11 and done[:, 1].sum() == 0
    o, a = trainer.obs_size, trainer.action_size
    next_obs = rows[..., o + a:2 * o + a]
    # The terminal transition keeps the state the robot fell into as its next state ...
    torch.testing.assert_close(next_obs[4, 0], torch.from_numpy(calls[4]).float())
    # ... the next one starts from a reset, and the others chain as usual.
    assert not torch.equal(rows[5, 0, :o], next_obs[4, 0])
    torch.testing.assert_close(rows[4, 0, :o], next_obs[3, 0])
    torch.testing.assert_close(rows[5:, 1, :o], next_obs[4:-1, 1])
    with pytest.raises(ValueError, match="cannot fall over"):
        tiny_config(tmp_path, robot="arm", terminate_on_flip=True).validate()


def test_terminal_transitions_do_not_bootstrap(tmp_path):
    agent = SkillAgent(tiny_config(tmp_path), obs_size=5, action_size=3, skill_input_size=2,
                       generator=torch.Generator().manual_seed(0))
    generator = torch.Generator().manual_seed(1)
    batch = [torch.randn(8, 5, generator=generator), torch.rand(8, 3, generator=generator) * 2 - 1,
             torch.randn(8, 5, generator=generator), torch.randn(8, 2, generator=generator),
             torch.randn(8, 2, generator=generator), torch.tensor([[1.0, 0.0]] * 8), torch.zeros(8, 1)]
    noise = (torch.zeros(8, 3), torch.zeros(8, 3))
    live, _ = agent.losses(tuple(batch), *noise)
    far_next = list(batch)
    far_next[2] = batch[2] + 100.0  # a very different next state changes the bootstrapped target
    moved, _ = agent.losses(tuple(far_next), *noise)
    assert not torch.isclose(live, moved)
    batch[-1], far_next[-1] = torch.ones(8, 1), torch.ones(8, 1)
    terminal, _ = agent.losses(tuple(batch), *noise)
    terminal_far, _ = agent.losses(tuple(far_next), *noise)
    torch.testing.assert_close(terminal, terminal_far)


def test_buffers_written_before_the_done_column_load_as_never_done(tmp_path):
    trainer = Trainer(tiny_config(tmp_path, epochs=1, updates_per_epoch=0))
    trainer.collect()
    state = trainer.replay.state_dict()
    old = {**state, "storage": state["storage"][:, :-1]}
    fresh = Trainer(tiny_config(tmp_path / "b", epochs=1))
    fresh.replay.load_state_dict(old)
    torch.testing.assert_close(fresh.replay.storage[: fresh.replay.size], state["storage"])


def test_fine_tune_starts_from_the_checkpoint_with_new_settings(tmp_path):
    source = Trainer(tiny_config(tmp_path / "a", epochs=2))
    source.run(progress=False)
    checkpoint = source.run_dir / "checkpoint.pt"
    tuned = Trainer.fine_tune_from(checkpoint, epochs=3, skill_switch_every=4,
                                   out=str(tmp_path / "tuned"))
    assert tuned.config.skill_switch_every == 4 and tuned.config.hidden_size == 16
    assert (tuned.epoch, tuned.env_steps, tuned.updates) == (2, source.env_steps, source.updates)
    for key, value in source.agent.state_dict().items():
        torch.testing.assert_close(tuned.agent.state_dict()[key], value, rtol=0, atol=0, msg=key)
    assert tuned.replay.size == source.replay.size
    tuned.run(progress=False)
    assert tuned.epoch == 3 and (tmp_path / "tuned" / "metra" / "ant_s0" / "policy.pt").is_file()
    assert load_checkpoint(checkpoint)["epoch"] == 2, "the source checkpoint was touched"
    with pytest.raises(ValueError, match="holds the checkpoint it starts from"):
        Trainer.fine_tune_from(checkpoint, out=source.config.out)
    with pytest.raises(CheckpointError, match="does not fit this config"):
        Trainer.fine_tune_from(checkpoint, hidden_size=8, out=str(tmp_path / "wide"))


def test_object_aware_arm_training_records_its_observation(tmp_path):
    trainer = Trainer(tiny_config(tmp_path, robot="arm", observe_object=True, epochs=1))
    assert trainer.obs_size == 12
    trainer.run(progress=False)
    policy = primitives.load(trainer.run_dir / "policy.pt")
    assert (policy.obs_size, policy.observation, policy.observes_object) == (
        12, "proprioception+object", True)
    obs, _ = trainer.envs[0].reset(seed=0)
    assert policy(obs, np.array([1.0, 0.0])).shape == (3,)
    assert not primitives.load("arm").observes_object  # files from before: proprioception only


def test_object_aware_ant_starts_as_the_shipped_ant_and_counts_the_sleds_travel(tmp_path):
    """init_policy: the new inputs' first-layer rows start at zero, so the policy acts exactly as
    the file's; the coverage of the sled counts its travel from a start drawn on a circle."""
    config = tiny_config(tmp_path, robot="ant", observe_object=True, skill_input="xy+object",
                         init_policy="ant", hidden_size=128, epochs=1)
    trainer = Trainer(config)
    assert (trainer.obs_size, trainer.skill_input_size) == (33, 4)
    assert (trainer.coverage_key, trainer.coverage_cell, trainer.coverage_from_start) == (
        "object_xy", 0.5, True)
    shipped = primitives.load("ant")
    rng = np.random.default_rng(0)
    obs, z = rng.standard_normal((5, 33)), objectives.sample_skills(rng, 5, 2)
    acted = trainer.agent.act(torch.as_tensor(obs, dtype=torch.float32),
                              torch.as_tensor(z, dtype=torch.float32), deterministic=True).numpy()
    np.testing.assert_array_equal(acted, shipped(obs[:, :27], z))
    trainer.run(progress=False)
    assert primitives.load(trainer.run_dir / "policy.pt").observes_object
    with pytest.raises(CheckpointError, match="init_policy.*same widths"):
        Trainer(tiny_config(tmp_path, robot="ant", observe_object=True, init_policy="ant"))
    with pytest.raises(ValueError, match="no primitive shipped for 'nothing'"):
        Trainer(tiny_config(tmp_path, robot="ant", init_policy="nothing", hidden_size=128))


def test_object_bearing_range_places_the_sled_in_training_and_in_evaluation(tmp_path):
    """The sled's start bearing follows ``object_bearing_range`` in the trainer's envs, its
    evaluation envs and ``primitives.evaluate``; other robots and runs without the object refuse it."""
    from primitives.evaluate import evaluate

    behind = (np.pi - 0.1, np.pi)
    trainer = Trainer(tiny_config(tmp_path, robot="ant", observe_object=True,
                                  object_bearing_range=behind, epochs=1))
    for env in trainer.envs:
        env.reset(seed=3)
        x, y = env.object_position()
        assert x < -1.4 and abs(y) < 0.2, (x, y)  # 1.5 m behind the ant, which faces +x
    trainer.run(progress=False)
    ahead = evaluate("ant", None, rollouts=2, steps=2, with_object=True)
    round_back = evaluate("ant", None, rollouts=2, steps=2, with_object=True,
                          object_bearing_range=behind)
    assert ahead["object_bearing_range"] is None and round_back["object_bearing_range"] == list(behind)
    env = make_env(robot_spec("ant"), None, True, object_bearing_range=behind)
    env.reset(seed=0)
    assert env.object_position()[0] < -1.4
    with pytest.raises(ValueError, match="needs observe_object"):
        TrainConfig(robot="ant", object_bearing_range=behind).validate()
    with pytest.raises(ValueError, match="arm's skill env does not take it"):
        TrainConfig(robot="arm", observe_object=True, object_bearing_range=behind).validate()
    with pytest.raises(ValueError, match="low <= high"):
        TrainConfig(robot="ant", observe_object=True, object_bearing_range=(1.0, 0.0)).validate()
    with pytest.raises(ValueError, match="arm's skill env does not take it"):
        evaluate("arm", None, rollouts=1, steps=1, object_bearing_range=behind)
    from primitives.evaluate import main as evaluate_main

    out = tmp_path / "coverage.json"
    evaluate_main(["--robot", "ant", "--primitives", "random", "--with-object", "--episodes", "2",
                   "--max-cycles", "2", "--object-bearing-range", "-3.1416", "3.1416", "--object-mass",
                   "15", "--start-heading", "1.5708", "--json", str(out)])
    written = json.loads(out.read_text())
    assert (written["object_bearing_range"], written["object_mass_kg"], written["start_heading"]) == (
        [-3.1416, 3.1416], 15.0, 1.5708)
    assert 0 <= written["directions_reached_of_8"] <= 8
    with pytest.raises(ValueError, match="object_friction must be a finite number >= 0"):
        TrainConfig(robot="ant", observe_object=True, object_friction=-1.0).validate()
    with pytest.raises(ValueError, match="takes it only with its object"):
        make_env(robot_spec("ant"), None, False, object_friction=0.1)


@pytest.mark.parametrize("bad", [(1.0, 0.0), (0.0,), (0.0, 1.0, 2.0), "ab", (math.nan, 1.0), (True, 1.0)])
def test_the_sleds_bearing_range_is_refused_by_the_env_and_the_config(bad):
    """One check (`coopskill_envs.core.checks.check_range`) behind both: the skill env's argument
    and the trainer's field."""
    with pytest.raises(ValueError, match="object_bearing_range must be finite"):
        make_env(robot_spec("ant"), None, True, object_bearing_range=bad)
    with pytest.raises(ValueError, match="object_bearing_range must be finite"):
        TrainConfig(robot="ant", observe_object=True, object_bearing_range=bad).validate()


def test_start_heading_turns_the_ant_and_its_sled(tmp_path):
    """start_heading pi/2 (the bar tasks' ants): the ant faces +y and the sled lies ahead of it."""
    trainer = Trainer(tiny_config(tmp_path, robot="ant", observe_object=True, start_heading=math.pi / 2,
                                  object_bearing_range=(0.0, 0.0), epochs=0))
    env = trainer.envs[0]
    obs, _ = env.reset(seed=1)
    w, _, _, z = obs[1:5]
    assert 2.0 * math.atan2(z, w) == pytest.approx(math.pi / 2, abs=0.1)
    np.testing.assert_allclose(env.object_position(), [0.0, 1.5], atol=1e-9)
    facing_x = make_env(robot_spec("ant"), None, True, object_bearing_range=(0.0, 0.0))
    facing_x.reset(seed=1)
    np.testing.assert_allclose(facing_x.object_position(), [1.5, 0.0], atol=1e-9)
    with pytest.raises(ValueError, match="start_heading must be a finite number"):
        TrainConfig(robot="ant", start_heading=math.nan).validate()
    with pytest.raises(ValueError, match="arm's skill env does not take it"):
        TrainConfig(robot="arm", start_heading=1.0).validate()


@pytest.mark.parametrize("option, value", [("object_friction", 0.0765), ("object_mass", 15.0)])
def test_object_friction_and_mass_set_the_sleds_dry_friction(tmp_path, option, value):
    """Three times the coefficient or the mass: three times the 1.25 N, half the task's sled."""
    trainer = Trainer(tiny_config(tmp_path, robot="ant", observe_object=True, epochs=0,
                                  **{option: value}))
    env, default = trainer.envs[0], make_env(robot_spec("ant"), None, True)
    joint = env.model.joint("object_x").id
    ratio = env.model.dof_frictionloss[joint] / default.model.dof_frictionloss[joint]
    assert ratio == pytest.approx(3.0)
    assert default.model.dof_frictionloss[joint] == pytest.approx(1.25, abs=0.01)
    heavier = env.model.body("object").mass[0] / default.model.body("object").mass[0]
    assert heavier == pytest.approx(3.0 if option == "object_mass" else 1.0)


def test_coverage_from_the_start_centres_the_start_in_a_cell():
    from primitives.rollout import coverage

    still = np.full((3, 4, 2), [[7.3, -2.0]])  # three rollouts that never move, from one start
    still[1] += 10.0  # another start
    assert coverage(still, 0.5) == 2 and coverage(still, 0.5, from_start=True) == 1
    jitter = np.zeros((1, 3, 2))
    jitter[0, 1], jitter[0, 2] = [0.01, 0.01], [-0.01, -0.01]  # tiny moves about the origin
    assert coverage(jitter, 0.5) == 2 and coverage(jitter, 0.5, from_start=True) == 1


def test_directions_reached_counts_compass_sectors_of_far_travel():
    from primitives.rollout import directions_reached

    angles = np.deg2rad([0.0, 10.0, 90.0, 200.0, 330.0])  # sectors 0, 0, 2, 4, 7 (0: -22.5..22.5)
    starts = np.array([[5.0, 5.0]] * 5)
    paths = np.stack([starts, starts + 1.0 * np.stack([np.cos(angles), np.sin(angles)], 1)], 1)
    assert directions_reached(paths, 0.5) == 4
    assert directions_reached(paths, 1.5) == 0  # none went that far
    assert directions_reached(paths * [1.0, 0.1], 0.5, sectors=2) == 2


def test_evaluation_beside_the_object_for_random_and_proprioceptive_policies():
    from primitives.evaluate import evaluate

    for policy in (None, primitives.load("ant")):
        result = evaluate("ant", policy, rollouts=2, steps=5, with_object=True, parallel=2)
        assert result["with_object"] and result["from_start"] and result["cell_m"] == 0.5
        assert result["coverage"] >= 1
    with pytest.raises(ValueError, match="needs the ant's skill env with_object"):
        from primitives.policy import SkillPolicy

        state = checkpoint.load(primitives.shipped_weights("ant"), checkpoint.POLICY_FORMAT)
        object_aware = SkillPolicy({**state, "observation": "proprioception+object"})
        evaluate("ant", object_aware, rollouts=1, steps=2, with_object=False)


# --- the shipped primitives -------------------------------------------------------------------
def _displacements(robot: str, env_id: str, key: str, skills: np.ndarray, steps: int) -> np.ndarray:
    policy = primitives.load(robot)
    env = gymnasium.make(env_id).unwrapped
    out = []
    for i, z in enumerate(skills):
        obs, info = env.reset(seed=100 + i)
        start = info[key].copy()
        for _ in range(steps):
            obs, _, _, _, info = env.step(policy(obs, z))
        out.append(info[key] - start)
    return np.array(out)


def _directions(n: int) -> np.ndarray:
    angles = 2 * np.pi * np.arange(n) / n
    return np.stack((np.cos(angles), np.sin(angles)), axis=1)


def test_shipped_ant_skills_go_different_ways():
    skills = _directions(4)
    moves = _displacements("ant", "coopskill/AntSkill-v0", "torso_xy", skills, steps=100)
    distances = np.linalg.norm(moves, axis=1)
    assert distances.min() > 1.0, f"ant skills barely move: {distances}"
    unit = moves / distances[:, None]
    # Opposite skills go opposite ways; every pair of skills leaves in clearly different directions.
    for i in range(2):
        assert unit[i] @ unit[i + 2] < 0.0, f"skills {i} and {i + 2}: {moves}"
    cos = unit @ unit.T
    assert cos[~np.eye(4, dtype=bool)].max() < np.cos(np.deg2rad(30)), f"displacements {moves}"


def test_shipped_arm_skills_move_the_box():
    skills = _directions(8)
    box_moves = _displacements("arm", "coopskill/ArmSkill-v0", "box_xy", skills, steps=100)
    grip_moves = _displacements("arm", "coopskill/ArmSkill-v0", "grip_pos", skills, steps=100)
    box_distances = np.linalg.norm(box_moves, axis=1)
    assert box_distances.max() > 0.05, f"no skill moves the box more than 5 cm: {box_distances}"
    # Different skills leave the gripper in clearly different places.
    spread = np.linalg.norm(grip_moves[:, None] - grip_moves[None], axis=-1).max()
    assert spread > 0.1, f"gripper end points within {spread:.3f} m of each other"


def test_shipped_object_aware_arm_skills_push_the_box_different_ways():
    policy = primitives.load("arm_object")
    assert policy.observes_object and policy.obs_size == 12
    env = gymnasium.make("coopskill/ArmSkill-v0", observe_object=True).unwrapped
    moves = []
    for i, z in enumerate(_directions(8)):
        obs, info = env.reset(seed=100 + i)
        start = info["box_xy"].copy()
        for _ in range(100):
            obs, _, _, _, info = env.step(policy(obs, z))
        moves.append(info["box_xy"] - start)
    moves = np.array(moves)
    pushed = moves[np.linalg.norm(moves, axis=1) > 0.15]
    assert len(pushed) >= 5, f"fewer than 5 of 8 skills push the box 15 cm: {moves}"
    # Skills fan out: the box goes left and right of the arm, directions over 90 degrees apart.
    assert pushed[:, 1].max() > 0.1 and pushed[:, 1].min() < -0.1, f"box moves {moves}"
    unit = pushed / np.linalg.norm(pushed, axis=1, keepdims=True)
    assert (unit @ unit.T).min() < 0.0, f"box moves within 90 degrees of each other: {moves}"


def test_shipped_steerable_arm_skills_hold_still_at_zero_and_go_slower_at_half_speed():
    policy = primitives.load("arm_speed")
    assert (policy.skill_space, policy.observes_object, policy.has_phi) == ("ball", True, True)
    env = gymnasium.make("coopskill/ArmSkill-v0", observe_object=True).unwrapped
    travel = {}
    for length in (0.0, 0.5, 1.0):
        moves = []
        for i, z in enumerate(length * _directions(8)):
            obs, info = env.reset(seed=100 + i)
            start = info["box_xy"].copy()
            for _ in range(100):
                obs, _, _, _, info = env.step(policy(obs, z))
            moves.append(np.linalg.norm(info["box_xy"] - start))
        travel[length] = np.array(moves)
    # Measured when shipped: z = 0 moves no box, the mean travel is 0.13 m at half speed and
    # 0.27 m at full speed, and 7 of 8 full-speed skills push the box more than 15 cm.
    assert travel[0.0].max() < 0.01, f"z = 0 pushes the box: {travel[0.0]}"
    assert 0.25 < travel[0.5].mean() / travel[1.0].mean() < 0.75, f"travel by length {travel}"
    assert (travel[1.0] > 0.15).sum() >= 5, f"full-speed skills barely push: {travel[1.0]}"


def test_actor_warmup_keeps_the_policy_while_the_critics_learn(tmp_path):
    trainer = Trainer(tiny_config(tmp_path, epochs=2, updates_per_epoch=3, actor_warmup_updates=6))
    policy = [p.detach().clone() for p in trainer.agent.policy.parameters()]
    critic = [p.detach().clone() for p in trainer.agent.critic.parameters()]
    alpha = trainer.agent.log_alpha.detach().clone()
    trainer.run(progress=False)
    assert trainer.updates > 0
    assert all(torch.equal(a, b) for a, b in zip(policy, trainer.agent.policy.parameters()))
    assert torch.equal(alpha, trainer.agent.log_alpha.detach())
    assert any(not torch.equal(a, b) for a, b in zip(critic, trainer.agent.critic.parameters()))
    trainer.config.epochs = 4  # past the warm-up the actor learns
    trainer.run(progress=False)
    assert any(not torch.equal(a, b) for a, b in zip(policy, trainer.agent.policy.parameters()))


class _FallingEnv:
    """A stand-in skill env whose robot falls over at step ``fall_at`` (never: None)."""

    observation_space = gymnasium.spaces.Box(-1.0, 1.0, (1,))

    def __init__(self, fall_at):
        self.fall_at, self.t = fall_at, 0

    def reset(self, seed=None):
        self.t = 0
        return np.zeros(1), {"xy": np.zeros(2), "flipped": False}

    def step(self, action):
        self.t += 1
        fallen = self.fall_at is not None and self.t == self.fall_at  # up again at the next step
        return np.zeros(1), 0.0, False, False, {"xy": np.zeros(2), "flipped": fallen}


def test_rollout_counts_the_episodes_in_which_the_robot_fell_at_some_step():
    from primitives.evaluate import evaluate
    from primitives.rollout import rollout

    flipped = np.zeros(3, dtype=bool)
    rollout([_FallingEnv(2), _FallingEnv(None), _FallingEnv(5)], lambda obs, z: np.zeros((len(obs), 1)),
            np.zeros((3, 2)), 4, "xy", flipped=flipped, flip_key="flipped")
    assert flipped.tolist() == [True, False, False]
    shipped = evaluate("ant", primitives.load("ant"), rollouts=2, steps=5)
    assert shipped["upright_fraction"] == 1.0
    assert "upright_fraction" not in evaluate("arm", None, rollouts=1, steps=2)  # an arm cannot fall


def test_object_distance_places_the_sled_in_training_and_in_evaluation(tmp_path):
    """``object_distance`` (the trainer's and the evaluation's) sets how far ahead the sled starts."""
    from primitives.evaluate import evaluate
    from primitives.rollout import make_env

    trainer = Trainer(tiny_config(tmp_path, robot="ant", observe_object=True, object_distance=2.55, epochs=1))
    for env in (trainer.envs[0], make_env(robot_spec("ant"), None, True, object_distance=2.55)):
        env.reset(seed=0)
        assert np.linalg.norm(env.object_position()) == pytest.approx(2.55)
    far = evaluate("ant", None, rollouts=1, steps=2, with_object=True, object_distance=2.55)
    assert far["object_distance_m"] == 2.55
    with pytest.raises(ValueError, match="object_distance needs observe_object"):
        TrainConfig(robot="ant", object_distance=2.55).validate()
    with pytest.raises(ValueError, match="object_distance must be a finite number > 0"):
        TrainConfig(robot="ant", observe_object=True, object_distance=-1.0).validate()
