"""Watch a policy play a task: write a video, or a strip of frames side by side.

    python -m coopskill_envs.play --task two_ant_reach_v0 --policy random --video out.mp4
    python -m coopskill_envs.play --policy random --strip docs/images/two_ant_reach_strip.png
    python -m coopskill_envs.play --policy random --video long.mp4 --episodes 5 --render-preset fast
    python -m baselines.play --task two_ant_bar_push_v2 --model MODEL.zip --video out.mp4

``--policy`` is ``random`` (uniform actions from a generator seeded with ``--seed``) or ``zero``;
``--model PATH`` plays a saved model instead. A policy in code is any callable
``policy(observations) -> actions`` over the agents' dicts
(:data:`Policy`), given to :func:`play`. Policy *files* are read by loaders that the caller of
:func:`main` passes in, by file suffix (:data:`PolicyLoader`): this package depends on no
trainer, so it reads none itself. ``python -m baselines.play`` is this command with the loader
of Stable-Baselines3 models (``.zip``). Episodes are reset with ``--seed + episode``.
``.mp4`` needs ``imageio-ffmpeg``, ``.gif`` only ``imageio`` (both in the ``train`` extra). On a
headless machine set ``MUJOCO_GL=egl`` (or ``osmesa``).

``--states PATH`` (with ``--strip``) also writes the physics state of each frame of the strip
(:class:`SceneStates`): :func:`render_scene_states` draws the same strip again from it, without
simulating, which is how ``scripts/build_docs.py --check`` compares the committed pictures on a
CPU whose floats, and so whose chaotic contacts, differ from the one that recorded them.

``--render-preset fast`` switches shadows, reflections and multisampling off, for videos of long
runs (about 10x the frame rate of software rendering, see docs/benchmarks.md).
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Literal

import mujoco
import numpy as np

import coopskill_envs
from coopskill_envs.core.checks import check_seed
from coopskill_envs.core.cli import check_retired_flags, run_main, usage_errors_on_one_line
from coopskill_envs.core.errors import PolicyError
from coopskill_envs.core.files import atomic_path
from coopskill_envs.core.multi_robot_env import RenderPreset

#: ``policy(observations) -> actions``, dicts keyed by agent.
Policy = Callable[[dict[str, np.ndarray]], dict[str, np.ndarray]]
#: ``loader(path, env, *, seed=...) -> Policy``: reads a policy file for ``env``'s agents.
PolicyLoader = Callable[..., Policy]
#: Frames kept per episode for a strip (a strip needs few; a kept 480x480 frame is 0.7 MB).
_STRIP_CANDIDATES = 50


def make_policy(
    spec: str, env, *, seed: int, loaders: Mapping[str, PolicyLoader] | None = None
) -> Policy:
    """``random``, ``zero``, or a file that one of ``loaders`` (by suffix) reads -> a `Policy`."""
    spaces = {agent: env.action_space(agent) for agent in env.possible_agents}
    if spec == "random":
        rng = np.random.default_rng(seed)
        return lambda obs: {a: rng.uniform(s.low, s.high).astype(s.dtype) for a, s in spaces.items()}
    if spec == "zero":
        return lambda obs: {a: np.zeros(s.shape, s.dtype) for a, s in spaces.items()}
    loaders = dict(loaders or {})
    path = Path(spec)
    files = f"a {'/'.join(sorted(loaders))} file" if loaders else "a policy file"
    loader = loaders.get(path.suffix.lower())
    if loader is None:
        hint = "" if loaders else " (SB3 models play through `python -m baselines.play`)"
        raise PolicyError(f"--model must be {files}, got {spec!r}{hint}")
    if not path.exists():
        raise PolicyError(f"--model: no file at {spec} (expected {files})")
    if not path.is_file():
        raise PolicyError(f"--model: {spec} is a folder, expected {files}")
    return loader(path, env, seed=seed)


def play(env, policy: Policy, *, episodes: int, seed: int,
         on_frame: Callable[[int, np.ndarray], None]) -> list[bool]:
    """Run ``episodes`` episodes of ``env`` (made with ``render_mode="rgb_array"``), reset with
    ``seed + episode``; ``on_frame(step, frame)`` gets every frame, ``step`` counting from 0 at each
    reset. Returns whether each episode reached success at some step."""
    if episodes <= 0:
        raise ValueError(f"episodes must be a positive integer, got {episodes}")
    successes = []
    for episode in range(episodes):
        observations, _ = env.reset(seed=seed + episode)
        on_frame(0, env.render())
        success, step = False, 0
        while env.agents:
            observations, _, _, _, infos = env.step(policy(observations))
            success |= bool(next(iter(infos.values()))["is_success"])
            step += 1
            on_frame(step, env.render())
        successes.append(success)
    return successes


def strip_picks(frames: int, count: int) -> list[int]:
    """The indices of ``count`` frames spread evenly over ``frames`` (first and last included)."""
    return [int(i) for i in np.linspace(0, frames - 1, count).round()]


def strip_image(picks: Sequence[np.ndarray], *, gap: int = 4) -> np.ndarray:
    """The frames side by side with a white gap of ``gap`` pixels."""
    spacer = np.full((picks[0].shape[0], gap, 3), 255, dtype=np.uint8)
    tiles = [part for frame in picks for part in (frame, spacer)][:-1]
    return np.concatenate(tiles, axis=1)


def write_png(image: np.ndarray, path: Path) -> None:
    import imageio.v2 as imageio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    imageio.imwrite(path, image, format="png")  # whatever its suffix (a temp name)


def write_strip(frames: Sequence[np.ndarray], path: Path, *, count: int, gap: int = 4) -> None:
    """``count`` frames spread evenly over ``frames``, side by side with a white gap, as a PNG."""
    write_png(strip_image([frames[i] for i in strip_picks(len(frames), count)], gap=gap), path)


@dataclasses.dataclass(frozen=True)
class SceneStates:
    """The physics state of each frame of a picture: enough to draw it again without simulating.

    A frame is ``reset(seed=seed)`` (which places the goal markers and the bar's look), then the
    frame's ``qpos`` and mocap poses, forwarded and rendered at ``width`` x ``height``.
    """

    task: str
    """the registered task name"""
    seed: int
    """the seed of the episode's reset"""
    width: int
    """frame width, pixels"""
    height: int
    """frame height, pixels"""
    gap: int
    """white pixels between frames"""
    qpos: np.ndarray
    """(frames, nq) joint positions"""
    mocap_pos: np.ndarray
    """(frames, nmocap, 3) mocap body positions"""
    mocap_quat: np.ndarray
    """(frames, nmocap, 4) mocap body orientations"""

    @staticmethod
    def frame_of(env) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The current frame's state of ``env`` (copies)."""
        return env.data.qpos.copy(), env.data.mocap_pos.copy(), env.data.mocap_quat.copy()

    @classmethod
    def of_frames(cls, frames: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray]], *, task: str, seed: int,
                  width: int, height: int, gap: int) -> SceneStates:
        qpos, mocap_pos, mocap_quat = (np.stack(part) for part in zip(*frames))
        return cls(task, seed, width, height, gap, qpos, mocap_pos, mocap_quat)

    def save(self, path: Path) -> None:
        """Write to ``path`` (.npz) through a temporary file, so a kill leaves the old file whole."""
        fields = {field.name: getattr(self, field.name) for field in dataclasses.fields(self)}
        with atomic_path(path) as temp, open(temp, "wb") as f:
            np.savez_compressed(f, **fields)

    @classmethod
    def load(cls, path: Path) -> SceneStates:
        """Read a file written by :meth:`save`; a ``ValueError`` naming the file if it is not one."""
        names = [field.name for field in dataclasses.fields(cls)]
        try:
            data = np.load(path)
        except (OSError, EOFError, ValueError) as error:
            raise ValueError(f"{path}: cannot read scene states ({error})") from error
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise ValueError(f"{path}: not a scene-states file (.npz), it holds one array")
        with data:
            missing = sorted(set(names) - set(data.files))
            if missing:
                raise ValueError(f"{path}: not a scene-states file, it lacks {missing}")
            values = {name: data[name] for name in names}
        values["task"] = str(values["task"])
        for name in ("seed", "width", "height", "gap"):
            values[name] = int(values[name])
        return cls(**values)


def render_scene_states(states: SceneStates, *, seed: int | None = None) -> np.ndarray:
    """Draw the picture of ``states`` again (``seed`` replaces its reset's seed, e.g. in a test)."""
    env = coopskill_envs.load_env_module(states.task).parallel_env(
        render_mode="rgb_array", width=states.width, height=states.height)
    try:
        if states.qpos.shape[1] != env.model.nq:
            raise ValueError(f"{states.task}: the states have {states.qpos.shape[1]} joint positions, "
                             f"the model has {env.model.nq}")
        env.reset(seed=states.seed if seed is None else seed)
        frames = []
        for qpos, mocap_pos, mocap_quat in zip(states.qpos, states.mocap_pos, states.mocap_quat):
            env.data.qpos[:], env.data.mocap_pos[:], env.data.mocap_quat[:] = qpos, mocap_pos, mocap_quat
            env.data.qvel[:] = 0.0
            mujoco.mj_forward(env.model, env.data)
            frames.append(env.render().copy())
    finally:
        env.close()
    return strip_image(frames, gap=states.gap)


def _frame_bar(total: int):
    """A tqdm bar of rendered frames on stderr (at most ``total``: an episode can end early),
    where tqdm is installed (it is not a core dependency) and stderr is a terminal; else None."""
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=total, unit="frame", desc="rendering", disable=None, dynamic_ncols=True)


@dataclasses.dataclass
class PlayConfig:
    """Settings of ``python -m coopskill_envs.play``."""

    task: str = "two_ant_reach_v0"
    """task name, one of coopskill_envs.list_envs()"""
    policy: Literal["random", "zero"] = "random"
    """the actions without a model: uniform random ones (seeded with --seed), or zero"""
    model: Path | None = None
    """a saved model to play instead of --policy, a file this command reads (see above)"""
    video: Path | None = None
    """write the episodes to this .mp4 or .gif"""
    strip: Path | None = None
    """write a PNG strip of the first episode's frames"""
    strip_frames: int = 4
    """frames in the strip"""
    states: Path | None = None
    """with --strip: also write the strip's frame states (.npz, SceneStates)"""
    episodes: int = 1
    """how many episodes to play (> 0)"""
    seed: int = 0
    """seed of the resets (episode k: seed + k) and of 'random'"""
    max_cycles: int | None = None
    """episode length, env steps; None: the task's"""
    render_preset: RenderPreset = "default"
    """'fast': no shadows, reflections or multisampling"""
    width: int = 480
    """frame width, pixels"""
    height: int = 480
    """frame height, pixels"""

    def __post_init__(self) -> None:
        coopskill_envs.check_env_name(self.task)
        check_seed("--seed", self.seed)
        if self.video is None and self.strip is None:
            raise ValueError("give --video PATH and/or --strip PATH")
        if self.video is not None and self.video.suffix.lower() not in (".mp4", ".gif"):
            raise ValueError(f"--video must end in .mp4 or .gif, got {self.video}")
        if self.states is not None and self.strip is None:
            raise ValueError("--states needs --strip (it records the strip's frames)")
        for flag, value in (("--strip-frames", self.strip_frames), ("--episodes", self.episodes),
                            ("--width", self.width), ("--height", self.height)):
            if value <= 0:
                raise ValueError(f"{flag} must be a positive integer, got {value}")
        if self.max_cycles is not None and self.max_cycles <= 0:
            raise ValueError(f"--max-cycles must be a positive number of env steps, got {self.max_cycles}")


def main(
    argv: Sequence[str] | None = None, *, loaders: Mapping[str, PolicyLoader] | None = None,
    description: str | None = None, prog: str = "python -m coopskill_envs.play",
) -> None:
    """The command line; ``loaders`` read policy files by suffix (see the module docstring)."""
    import tyro

    files = " or ".join(f"a {suffix} file" for suffix in sorted(loaders or {})) or "none"
    description = (description or __doc__) + f"\n--model here: {files}."
    argv = check_retired_flags(sys.argv[1:] if argv is None else argv)
    with usage_errors_on_one_line():
        args = tyro.cli(PlayConfig, args=argv, description=description, prog=prog)

    import imageio.v2 as imageio

    env_kwargs = {"render_mode": "rgb_array", "width": args.width, "height": args.height}
    if args.max_cycles is not None:
        env_kwargs["max_cycles"] = args.max_cycles
    env = coopskill_envs.load_env_module(args.task).parallel_env(**env_kwargs)
    env.render_preset = args.render_preset
    fps = env.metadata["render_fps"]
    spec = args.policy if args.model is None else str(args.model)
    policy = make_policy(spec, env, seed=args.seed, loaders=loaders)
    writer = None
    if args.video is not None:
        args.video.parent.mkdir(parents=True, exist_ok=True)
        if args.video.suffix.lower() == ".gif":
            writer = imageio.get_writer(args.video, duration=1.0 / fps)
        else:
            writer = imageio.get_writer(args.video, fps=fps, macro_block_size=1)
    strip: list[np.ndarray] = []
    strip_states: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    stride = max(1, env.max_cycles // _STRIP_CANDIDATES)
    frames_written, episodes_seen = 0, 0
    bar = _frame_bar(args.episodes * (env.max_cycles + 1))

    def on_frame(step: int, frame: np.ndarray) -> None:
        nonlocal frames_written, episodes_seen
        if bar is not None:
            bar.update(1)
        if writer is not None:
            writer.append_data(frame)
            frames_written += 1
        episodes_seen += step == 0
        if episodes_seen == 1 and step % stride == 0:  # the strip shows the first episode
            strip.append(frame)
            strip_states.append(SceneStates.frame_of(env))

    try:
        successes = play(env, policy, episodes=args.episodes, seed=args.seed, on_frame=on_frame)
    finally:
        if bar is not None:
            bar.close()
        if writer is not None:
            writer.close()
        env.close()
    if writer is not None:
        print(f"wrote {args.video} ({frames_written} frames at {fps} fps)")
    if args.strip is not None:
        picks = strip_picks(len(strip), args.strip_frames)
        write_png(strip_image([strip[i] for i in picks]), args.strip)
        print(f"wrote {args.strip} ({args.strip_frames} frames)")
        if args.states is not None:
            SceneStates.of_frames([strip_states[i] for i in picks], task=args.task, seed=args.seed,
                                  width=args.width, height=args.height, gap=4).save(args.states)
            print(f"wrote {args.states}")
    print(f"{args.task}, policy {spec}: success in {sum(successes)} of {len(successes)} episodes")


def cli() -> None:
    """The ``coopskill-play`` command: `main` with one-line errors (`coopskill_envs.core.cli`)."""
    run_main(main)


if __name__ == "__main__":
    cli()
