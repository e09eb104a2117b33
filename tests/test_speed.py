"""The speed paths of issue 15: bf16 updates, the evaluation process, the flags, the progress lines."""

from __future__ import annotations

import csv
import functools
import io
import os
import subprocess
import sys
import textwrap

import gymnasium
import numpy as np
import pytest
import torch
from helpers import LinearPrimitive

from baselines import flat_her, flat_marl, hier_her
from primitives import precision


class _BoxEnv(gymnasium.Env):
    observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (6,), np.float32)
    action_space = gymnasium.spaces.Box(-1.0, 1.0, (2,), np.float32)

    def reset(self, *, seed=None, options=None):
        return np.zeros(6, np.float32), {}

    def step(self, action):
        return np.zeros(6, np.float32), 0.0, False, False, {}


def _sac(cls, *, width: int = 64):
    """An SB3 SAC (or subclass) with a replay buffer full of seeded random transitions."""
    from stable_baselines3.common.logger import configure

    model = cls("MlpPolicy", _BoxEnv(), batch_size=64, buffer_size=512, learning_starts=0,
                policy_kwargs={"net_arch": [width, width]}, device="cpu", seed=0)
    model.set_logger(configure(None, []))
    model._current_progress_remaining = 1.0
    rng = np.random.default_rng(0)
    buffer = model.replay_buffer
    buffer.observations[:] = rng.standard_normal(buffer.observations.shape)
    buffer.next_observations[:] = rng.standard_normal(buffer.next_observations.shape)
    buffer.actions[:] = rng.uniform(-1, 1, buffer.actions.shape)
    buffer.rewards[:] = rng.standard_normal(buffer.rewards.shape)
    buffer.full, buffer.pos = True, 0
    return model


def _train(model, steps: int) -> None:
    torch.manual_seed(1)
    np.random.seed(1)  # SB3's replay buffer samples from numpy's global generator
    model.train(gradient_steps=steps, batch_size=64)


def _parameters(model) -> list[torch.Tensor]:
    return [p.detach().clone() for p in model.policy.parameters()]


@pytest.mark.parametrize("name", ["BF16SAC", "BF16TQC"])
def test_bf16_updates_change_the_weights_and_stay_finite(name):
    from baselines.sac import precision

    model = _sac(getattr(precision, name))
    heads = [model.actor.mu, model.actor.log_std] + [q_net[-1] for q_net in model.critic.q_networks]
    assert all("forward" in vars(head) for head in heads)  # the output layers compute in fp32
    before = _parameters(model)
    _train(model, 5)
    after = _parameters(model)
    assert all(p.dtype == torch.float32 for p in after)  # weights stay fp32
    assert all(torch.isfinite(p).all() for p in after)
    assert sum(not torch.equal(a, b) for a, b in zip(before, after)) >= len(before) // 2


def test_bf16_sac_cast_cache_never_serves_weights_from_before_a_step():
    """BF16SAC keeps autocast's cast cache on, cleared after each optimiser step; the result
    must equal recasting every weight at every use (cache off)."""
    from baselines.sac.precision import BF16SAC, BF16Updates

    class Uncached(BF16SAC):
        def train(self, gradient_steps, batch_size=64):
            with torch.autocast("cpu", dtype=torch.bfloat16, cache_enabled=False):
                super(BF16Updates, self).train(gradient_steps, batch_size)

    cached, uncached = _sac(BF16SAC), _sac(Uncached)
    _train(cached, 3)
    _train(uncached, 3)
    for a, b in zip(_parameters(cached), _parameters(uncached), strict=True):
        torch.testing.assert_close(a, b, rtol=0, atol=0)


def test_bf16_losses_are_close_to_fp32_on_the_same_batch():
    from stable_baselines3 import SAC

    from baselines.sac.precision import keep_output_layers_fp32

    model = _sac(SAC, width=256)
    np.random.seed(0)
    batch = model.replay_buffer.sample(256)
    target = torch.randn(256, 1, generator=torch.Generator().manual_seed(0))

    def critic_loss() -> torch.Tensor:
        q1, q2 = model.critic(batch.observations, batch.actions)
        return 0.5 * (torch.nn.functional.mse_loss(q1, target) + torch.nn.functional.mse_loss(q2, target))

    fp32 = critic_loss()
    keep_output_layers_fp32(model)
    with precision.autocast(True):
        bf16 = critic_loss()
    assert bf16.dtype == torch.float32
    torch.testing.assert_close(bf16, fp32, rtol=2e-2, atol=1e-3)


def test_bf16_skill_agent_update_is_close_to_fp32():
    from primitives.agent import STAT_NAMES, SkillAgent
    from primitives.config import TrainConfig

    stats, weights = {}, {}
    for mode in ("off", "on"):
        config = TrainConfig(hidden_size=256, skill_hidden_size=64, batch_size=256, bf16=mode, device="cpu")
        generator = torch.Generator().manual_seed(0)
        agent = SkillAgent(config, obs_size=27, action_size=8, skill_input_size=2, generator=generator)
        assert agent.bf16 == (mode == "on")
        data = torch.Generator().manual_seed(1)
        batch = (torch.randn(256, 27, generator=data), torch.rand(256, 8, generator=data) * 2 - 1,
                 torch.randn(256, 27, generator=data), torch.randn(256, 2, generator=data),
                 torch.randn(256, 2, generator=data),
                 torch.nn.functional.normalize(torch.randn(256, 2, generator=data), dim=1),
                 torch.zeros(256, 1))
        initial = [p.detach().clone() for p in agent.parameters()]
        stats[mode] = agent.update(batch)
        weights[mode] = [p.detach() for p in agent.parameters()]
        assert all(torch.isfinite(p).all() for p in weights[mode])
        assert any(not torch.equal(a, b) for a, b in zip(initial, weights[mode]))
    critic = STAT_NAMES.index("losses/critic")
    torch.testing.assert_close(stats["on"][critic], stats["off"][critic], rtol=3e-2, atol=1e-3)


def test_bf16_runs_where_onednn_may_not_use_amx():
    """``--bf16 on`` on a CPU without AMX: emulated here by capping oneDNN's ISA at AVX2."""
    script = textwrap.dedent("""
        import torch
        from baselines.sac.precision import BF16SAC
        from test_speed import _sac, _train
        model = _sac(BF16SAC)
        _train(model, 2)
        assert all(torch.isfinite(p).all() for p in model.policy.parameters())
        print("ok")
    """)
    env = {**os.environ, "ONEDNN_MAX_CPU_ISA": "AVX2",
           "PYTHONPATH": os.pathsep.join([os.path.dirname(__file__), os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().endswith("ok")


@pytest.mark.parametrize("amx, avx512_bf16", [(False, False), (True, False), (False, True), (True, True)])
def test_bf16_auto_follows_the_cpus_bf16_units_and_flags_are_validated(monkeypatch, amx, avx512_bf16):
    """auto: bf16 where the CPU has AMX tiles or AVX-512 bf16 dot products, fp32 elsewhere."""
    monkeypatch.setattr(precision, "has_amx", lambda: amx)
    monkeypatch.setattr(precision, "has_avx512_bf16", lambda: avx512_bf16)
    assert precision.has_bf16_units() is (amx or avx512_bf16)
    assert precision.resolve_bf16("auto") is (amx or avx512_bf16)
    assert precision.resolve_bf16("on") is True
    assert precision.resolve_bf16("auto", "cuda") is False
    assert precision.resolve_bf16("off") is False
    with pytest.raises(ValueError, match=r"bf16 must be one of \['auto', 'on', 'off'\], got 'yes'"):
        precision.resolve_bf16("yes")
    with pytest.raises(ValueError, match="device must be one of"):
        precision.resolve_device("tpu")
    assert precision.resolve_device("cpu") == torch.device("cpu")
    if not torch.cuda.is_available():
        assert precision.resolve_device("auto") == torch.device("cpu")
        with pytest.raises(ValueError, match="torch sees no GPU"):
            precision.resolve_device("cuda")
    with pytest.raises(ValueError, match="bf16 must be one of"):
        hier_her.HierHerConfig(bf16="maybe")
    with pytest.raises(ValueError, match="device must be one of"):
        flat_her.FlatHerConfig(device="tpu")
    with pytest.raises(ValueError, match="device must be one of"):
        flat_marl.FlatMarlConfig(device="gpu")
    with pytest.raises(ValueError, match="log_every_s must be positive"):
        hier_her.HierHerConfig(log_every_s=0)
    import tyro

    from primitives.config import TrainConfig
    from primitives.train import TrainArgs

    with pytest.raises(ValueError, match="bf16 must be one of"):
        TrainConfig(bf16="fast").validate()
    with pytest.raises(ValueError, match="device must be one of"):
        TrainConfig(device="mps").validate()
    args = tyro.cli(TrainArgs, args=["--bf16", "on", "--device", "cpu"])
    assert (args.bf16, args.device) == ("on", "cpu")


def test_machine_line_names_the_matrix_isa():
    line = precision.machine_line()
    assert f"AMX {'yes' if precision.has_amx() else 'no'}" in line and "cores usable" in line
    assert "mujoco" in line and "cpu capability" in line


def _easy_reach_env(**kwargs):
    """Reach with goals 3 m wide, so that an untrained policy succeeds in some episodes."""
    from baselines.envs.hierarchy import SkillHierarchyEnv

    return SkillHierarchyEnv("two_ant_reach_v0", primitives=LinearPrimitive(),
                             task_kwargs={"max_cycles": 60, "goal_tolerance": 3.0}, **kwargs)


def test_evaluation_process_gives_the_in_process_result():
    from stable_baselines3 import SAC

    from baselines.run.eval_worker import EvalWorker
    from baselines.run.evaluation import evaluate

    env = _easy_reach_env()
    model = SAC("MultiInputPolicy", env, policy_kwargs={"net_arch": [32, 32]}, seed=3, device="cpu",
                buffer_size=100)
    here = evaluate(lambda obs: model.predict(obs, deterministic=True)[0], env, episodes=4)
    assert 0 < here.success_rate  # a non-trivial comparison
    worker = EvalWorker(functools.partial(_easy_reach_env), model, episodes=4)
    try:
        worker.submit("snapshot", {k: v.clone() for k, v in model.actor.state_dict().items()})
        [(key, there)] = worker.results(wait=True)
    finally:
        worker.close()
    assert key == "snapshot"
    assert there == here


def test_evaluation_process_needs_a_picklable_factory():
    from stable_baselines3 import SAC

    from baselines.run.eval_worker import EvalWorker

    env = _easy_reach_env()
    model = SAC("MultiInputPolicy", env, policy_kwargs={"net_arch": [8, 8]}, device="cpu", buffer_size=100)
    with pytest.raises(ValueError, match="picklable env factory"):
        EvalWorker(lambda: _easy_reach_env(), model, episodes=1)


def _curve(config) -> list[dict[str, str]]:
    with open(config.run_dir / "curve.csv") as f:
        return list(csv.DictReader(f))


def test_training_with_the_evaluation_process_gives_the_same_curve(tmp_path):
    """Also trains end to end with bf16 updates (BF16SAC with HER's Dict observations)."""
    curves = {}
    for eval_process in (False, True):
        config = hier_her.HierHerConfig(
            env_steps=2000, learning_starts=500, eval_freq=500, eval_episodes=2, batch_size=32,
            out=tmp_path / str(eval_process), progress=False, max_cycles=60, bf16="on",
            eval_process=eval_process, env_process=False, buffer_size=20_000,
        )
        summary = hier_her.train(config, primitives=LinearPrimitive())
        assert summary["bf16"] is True and summary["device"] == "cpu"
        curves[eval_process] = _curve(config)
    assert [int(r["timesteps"]) for r in curves[True]] == [0, 50, 100, 150, 200]
    assert curves[True] == curves[False]


def test_plain_progress_lines_when_stdout_is_not_a_terminal(tmp_path, capsys):
    config = hier_her.HierHerConfig(
        env_steps=1200, learning_starts=400, eval_freq=600, eval_episodes=1, batch_size=16,
        out=tmp_path, max_cycles=40, log_every_s=1e-3, eval_process=False, env_process=False,
        buffer_size=20_000,
    )
    hier_her.train(config, primitives=LinearPrimitive())
    lines = capsys.readouterr().out.splitlines()
    progress = [line for line in lines if line.startswith("hier_her: ") and " steps (" in line]
    assert len(progress) >= 3
    assert "steps/s" in progress[-1] and "ETA" in progress[-1]
    assert any("last success rate" in line and "(at 60)" in line for line in progress)
    assert "hier_her: 120/120 steps (100%)" in progress[-1]
    assert "hier_her: training done, evaluating the final policy" in lines
    assert lines[-1].startswith("hier_her: final success rate")


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_terminal_bar_says_evaluating_and_counts_team_steps():
    from baselines.run.progress import TrainingProgress

    stream = _Terminal()
    rows: list[dict] = []
    progress = TrainingProgress("flat_marl (ppo)", total=40, units_per_call=4, rows=rows,
                                row_step="low_level_steps", stream=stream)
    progress._on_training_start()
    for _ in range(10):
        progress._on_step()
    rows.append({"timesteps": 80, "low_level_steps": 40, "success_rate": 0.25})
    progress._on_training_end()
    assert progress.bar.n == 40
    assert "evaluating the final policy" in stream.getvalue()
    progress.close()
    assert "40/40" in stream.getvalue() and "success=0.25" in stream.getvalue()


def test_flat_marl_progress_counts_team_steps(tmp_path, capsys):
    config = flat_marl.FlatMarlConfig(
        env_steps=64, num_copies=2, n_steps=16, n_epochs=1, batch_size=32, eval_freq=64,
        eval_episodes=1, max_cycles=20, out=tmp_path, log_every_s=1e-3,
    )
    flat_marl.train(config)
    progress = [line for line in capsys.readouterr().out.splitlines() if " steps (" in line]
    assert progress[-1].startswith("flat_marl (ppo): 64/64 steps (100%)")


def test_a_failure_in_the_evaluation_process_is_raised_in_the_trainer():
    from stable_baselines3 import SAC

    from baselines.envs.hierarchy import SkillHierarchyEnv
    from baselines.run.eval_worker import EvalWorker, EvalWorkerError

    model = SAC("MultiInputPolicy", _easy_reach_env(), policy_kwargs={"net_arch": [8, 8]}, device="cpu",
                buffer_size=100)
    worker = EvalWorker(functools.partial(SkillHierarchyEnv, "no_such_task_v0"), model, episodes=1)
    try:
        worker.submit(0, model.actor.state_dict())
        with pytest.raises(EvalWorkerError, match="no_such_task_v0"):
            worker.results(wait=True)
    finally:
        worker.close()


@pytest.mark.parametrize("name", ["SAC", "TQC", "BF16SAC"])
def test_lean_actor_step_trains_bit_for_bit_as_sb3_does(name):
    """LeanActorStep skips the critics' weight gradients of the actor's loss, which SB3 discards."""
    from sb3_contrib import TQC
    from stable_baselines3 import SAC

    from baselines.sac.lean_updates import LeanActorStep
    from baselines.sac.precision import BF16SAC

    base = {"SAC": SAC, "TQC": TQC, "BF16SAC": BF16SAC}[name]
    lean = type(f"Lean{name}", (LeanActorStep, base), {})
    models = [_sac(base, width=32), _sac(lean, width=32)]
    for model in models:
        _train(model, 30)
    plain, skipped = (_parameters(model) for model in models)
    assert all(torch.equal(a, b) for a, b in zip(plain, skipped))
    untrained = _parameters(_sac(base, width=32))
    assert any(not torch.equal(a, b) for a, b in zip(plain, untrained))
    # Between two steps the critics take gradients again (their next loss needs them).
    assert all(p.requires_grad for p in models[1].critic.parameters())
