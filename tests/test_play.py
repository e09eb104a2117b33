"""`python -m coopskill_envs.play`: videos and strips of every task, and the render presets."""

from __future__ import annotations

import imageio.v2 as imageio
import numpy as np
import pytest

from coopskill_envs import play, two_ant_reach_v0
from coopskill_envs.core.errors import PolicyError


def test_random_video_and_strip_of_every_task(env_module, tmp_path):
    name = env_module.__name__.rpartition(".")[2]
    video, strip = tmp_path / "out.gif", tmp_path / "strip.png"
    play.main(["--task", name, "--policy", "random", "--video", str(video), "--strip", str(strip),
               "--max-cycles", "6", "--width", "64", "--height", "48", "--render-preset", "fast"])
    assert len(imageio.mimread(video)) == 7  # the reset frame and one per step
    image = imageio.imread(strip)
    assert image.shape == (48, 4 * 64 + 3 * 4, 3)
    assert image.std() > 1.0


def test_sb3_policy_must_fit_the_task(tmp_path):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    from baselines.play import LOADERS

    model = PPO("MlpPolicy", make_vec_env("Pendulum-v1"), n_steps=8, batch_size=8, device="cpu")
    model.save(tmp_path / "pendulum.zip")
    env = two_ant_reach_v0.parallel_env()
    with pytest.raises(PolicyError, match=r"expected one agent's \(\(35,\), \(8,\)\)"):
        play.make_policy(str(tmp_path / "pendulum.zip"), env, seed=0, loaders=LOADERS)
    with pytest.raises(PolicyError, match=r"--model must be a \.zip file, got 'greedy'$"):
        play.make_policy("greedy", env, seed=0, loaders=LOADERS)


def test_a_policy_file_needs_a_loader(tmp_path):
    """The env layer reads no policy file itself; the caller of `main` passes the loaders."""
    env = two_ant_reach_v0.parallel_env()
    with pytest.raises(PolicyError, match="SB3 models play through `python -m baselines.play`"):
        play.make_policy(str(tmp_path / "model.zip"), env, seed=0)
    seen = []

    def loader(path, env, *, seed):
        seen.append((path.name, seed))
        return play.make_policy("zero", env, seed=seed)

    (tmp_path / "model.ctl").write_text("a controller file the loader reads")
    with pytest.raises(PolicyError, match="no file at"):
        play.make_policy(str(tmp_path / "missing.ctl"), env, seed=0, loaders={".ctl": loader})
    strip = tmp_path / "strip.png"
    play.main(["--model", str(tmp_path / "model.ctl"), "--strip", str(strip), "--max-cycles", "2",
               "--width", "32", "--height", "32", "--render-preset", "fast"], loaders={".ctl": loader})
    assert seen == [("model.ctl", 0)] and strip.is_file()


def test_baselines_play_plays_an_sb3_model(tmp_path):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    from baselines import play as sb3_play
    from baselines.envs.vector_sb3 import BatchedVecEnv

    venv = BatchedVecEnv("two_ant_reach_v0", 1, max_cycles=4)
    PPO("MlpPolicy", venv, n_steps=8, batch_size=8, device="cpu").save(tmp_path / "model.zip")
    venv.close()
    video = tmp_path / "out.gif"
    sb3_play.main(["--model", str(tmp_path / "model.zip"), "--video", str(video), "--max-cycles", "3",
                   "--width", "32", "--height", "32", "--render-preset", "fast"])
    assert len(imageio.mimread(video)) == 4


def test_fast_preset_renders_the_same_scene():
    frames = {}
    for preset in ("default", "fast"):
        env = two_ant_reach_v0.parallel_env(render_mode="rgb_array", width=64, height=64)
        env.render_preset = preset
        env.reset(seed=0)
        frames[preset] = env.render().astype(float)
        env.close()
    assert frames["fast"].std() > 1.0
    # Same camera and objects, lit alike: close on average, but not identical (no shadows).
    assert 0.0 < np.abs(frames["fast"] - frames["default"]).mean() < 60.0
    with pytest.raises(ValueError, match="render_preset must be one of"):
        env.render_preset = "cinematic"


def test_envs_rendering_in_turn_each_draw_their_own_frame():
    # Gymnasium's MujocoRenderer does not switch GL contexts between renderers; the env does.
    first = two_ant_reach_v0.parallel_env(render_mode="rgb_array", width=64, height=48)
    first.reset(seed=0)
    frame = first.render().copy()
    second = two_ant_reach_v0.parallel_env(render_mode="rgb_array", width=32, height=32)
    second.render_preset = "fast"
    second.reset(seed=1)
    second.render()
    assert np.array_equal(first.render(), frame)
    first.close()
    second.close()


def test_a_skill_env_and_a_task_rendering_in_turn_each_draw_their_own_frame():
    import gymnasium

    import coopskill_envs

    coopskill_envs.register_skill_envs()
    skill = gymnasium.make("coopskill/AntSkill-v0", render_mode="rgb_array").unwrapped
    skill.reset(seed=0)
    frame = skill.render().copy()
    task = two_ant_reach_v0.parallel_env(render_mode="rgb_array", width=32, height=32,
                                         render_preset="fast")
    task.reset(seed=1)
    task.render()
    assert np.array_equal(skill.render(), frame)
    skill.close()
    task.close()
