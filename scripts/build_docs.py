"""Render every generated image of docs/ with one command, or check the committed ones.

    MUJOCO_GL=egl python scripts/build_docs.py                 # rewrite every image below
    MUJOCO_GL=egl python scripts/build_docs.py --group envs    # only the env pictures and strips
    MUJOCO_GL=egl python scripts/build_docs.py --check --group envs  # compare, write nothing

Each image is made by the project's own public command (``coopskill_envs.play``, the bar-push
calibration, ``primitives.evaluate``), run here as a subprocess exactly as the docs quote it, so
the docs, this script and the pictures cannot drift apart. The env pictures' commands also write
the physics state of every frame they show (``docs/images/states/<name>.npz``,
`coopskill_envs.play.SceneStates`).

``--check`` compares each committed picture with a fresh one. An env picture is drawn again from
its recorded states, so only rendering is re-run: the simulation that led there (a planner's
contacts, say) is chaotic, and another CPU's last-bit differences would end it elsewhere (the
rollouts themselves are checked by tests/test_cross_cpu.py). The other pictures are made again by
their commands. Software rendering (EGL, OSMesa) differs slightly between machines, so a picture
passes when its mean absolute difference is below :data:`MAX_MEAN_DIFFERENCE` grey levels and at
most :data:`MAX_CHANGED_FRACTION` of its pixels differ by more than :data:`CHANGED_LEVEL` levels;
a changed camera, goal, model or scene fails both.

The figures made from training runs (``compare.png``, ``hier_her_reach.png``, ``arm_bar_450k.png``)
are drawn by ``baselines.compare`` and the trainers from their run folders (docs/history.md), not
here: they record runs, not the current code.
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Literal

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
IMAGES = ROOT / "docs" / "images"

#: Tolerances of ``--check`` (8-bit levels; fractions of the picture's pixels).
MAX_MEAN_DIFFERENCE = 2.0
CHANGED_LEVEL = 32
MAX_CHANGED_FRACTION = 0.005

#: The tasks whose pictures the docs show, by the base name of their card.
_STRIP_TASKS = ("two_ant_reach", "two_ant_bar_push", "two_manipulator_bar_push", "two_jaco_bar_moving")


@dataclasses.dataclass(frozen=True)
class DocImage:
    """One generated picture: its file name under docs/images and the command that writes it."""

    name: str
    """file name under docs/images"""
    group: str
    """'envs' (rendered scenes, a few seconds each) or 'skills' (primitive coverage plots)"""
    argv: tuple[str, ...]
    """the command after ``python``; ``{out}`` stands for the folder the image is written to"""
    states: bool = False
    """whether the command also writes ``{out}/states/<name stem>.npz``, the frames' SceneStates"""

    @property
    def states_name(self) -> str:
        return f"states/{Path(self.name).stem}.npz"


def _env_version(task: str) -> str:
    import coopskill_envs

    versions = [name for name in coopskill_envs.list_envs() if name.rpartition("_v")[0] == task]
    if len(versions) != 1:
        raise ValueError(f"expected one registered version of {task!r}, found {versions}")
    return versions[0]


def doc_images() -> list[DocImage]:
    """Every generated image of docs/, in the order it is written."""
    images = [
        DocImage(
            f"{task}_strip.png", "envs",
            ("-m", "coopskill_envs.play", "--task", _env_version(task), "--policy", "random",
             "--seed", "1", "--max-cycles", "30", "--width", "320", "--height", "320",
             "--strip", f"{{out}}/{task}_strip.png", "--states", f"{{out}}/states/{task}_strip.npz"),
            states=True,
        )
        for task in _STRIP_TASKS
    ]
    images.append(DocImage(
        "two_ant_bar_push.png", "envs",
        ("experiments/bar_push_calibration.py", "images", "--out", "{out}"), states=True,
    ))
    images.append(DocImage(
        "two_manipulator_bar_push.png", "envs",
        ("experiments/bar_push_calibration.py", "images", "--out", "{out}"), states=True,
    ))
    coverage = {
        "ant_metra.png": ("--robot", "ant"),
        "ant_random.png": ("--robot", "ant", "--primitives", "random"),
        "ant_diayn.png": ("--robot", "ant", "--primitives", "primitives/weights/ant_diayn.pt"),
        "arm_metra.png": ("--robot", "arm", "--max-cycles", "100"),
        "arm_random.png": ("--robot", "arm", "--primitives", "random", "--max-cycles", "100"),
        "arm_object.png": ("--robot", "arm", "--primitives", "primitives/weights/arm_object.pt",
                           "--max-cycles", "100", "--title", "arm METRA, object-aware (arm_object)"),
    }
    images.extend(
        DocImage(name, "skills", ("-m", "primitives.evaluate", *args, "--plot", f"{{out}}/{name}"))
        for name, args in coverage.items()
    )
    return images


def render(images: list[DocImage], out: Path) -> None:
    """Run each image's command once (commands that write several images run once)."""
    done: set[tuple[str, ...]] = set()
    for image in images:
        argv = tuple(part.replace("{out}", str(out)) for part in image.argv)
        if argv in done:
            continue
        done.add(argv)
        print("python " + " ".join(image.argv), flush=True)
        subprocess.run([sys.executable, *argv], cwd=ROOT, check=True, stdout=subprocess.DEVNULL)


def difference(committed: Path, rendered: Path) -> str | None:
    """Why ``rendered`` is not ``committed`` within the tolerances, or None where it is."""
    import imageio.v2 as imageio

    if not committed.exists():
        return "no committed image"
    old = imageio.imread(committed).astype(np.int16)[..., :3]
    new = imageio.imread(rendered).astype(np.int16)[..., :3]
    if old.shape != new.shape:
        return f"shape {new.shape}, committed {old.shape}"
    gap = np.abs(old - new)
    mean = float(gap.mean())
    changed = float((gap.max(axis=-1) > CHANGED_LEVEL).mean())
    if mean > MAX_MEAN_DIFFERENCE or changed > MAX_CHANGED_FRACTION:
        return f"mean difference {mean:.2f} levels, {changed:.1%} of pixels changed"
    return None


def render_from_states(images: list[DocImage], out: Path) -> None:
    """Draw each image that has recorded states again from them (rendering only) into ``out``."""
    from coopskill_envs.play import SceneStates, render_scene_states, write_png

    for image in images:
        path = IMAGES / image.states_name
        if not path.exists():
            raise FileNotFoundError(f"{path}: no recorded states; rerun: MUJOCO_GL=egl python "
                                    "scripts/build_docs.py")
        write_png(render_scene_states(SceneStates.load(path)), out / image.name)


def check(images: list[DocImage]) -> list[str]:
    """The images that differ from what their states or commands render now, with the reason."""
    with tempfile.TemporaryDirectory() as folder:
        render_from_states([image for image in images if image.states], Path(folder))
        render([image for image in images if not image.states], Path(folder))
        return [
            f"docs/images/{image.name}: {reason}"
            for image in images
            if (reason := difference(IMAGES / image.name, Path(folder) / image.name)) is not None
        ]


@dataclasses.dataclass
class BuildDocsConfig:
    """Which pictures to write or check."""

    group: Literal["envs", "skills"] | None = None
    """only this group of pictures; None: all"""
    check: bool = False
    """compare with the committed images, write nothing (exit status 1 if one differs)"""


def main(argv: list[str] | None = None) -> int:
    import tyro

    from coopskill_envs.core.cli import usage_errors_on_one_line

    with usage_errors_on_one_line():
        args = tyro.cli(BuildDocsConfig, args=argv, description=__doc__, prog="python scripts/build_docs.py",
                        config=(tyro.conf.FlagCreatePairsOff,))
    images = [image for image in doc_images() if args.group in (None, image.group)]
    if args.check:
        stale = check(images)
        for line in stale:
            print(f"stale: {line}")
        if stale:
            print("rerun: MUJOCO_GL=egl python scripts/build_docs.py")
        return 1 if stale else 0
    IMAGES.mkdir(parents=True, exist_ok=True)
    render(images, IMAGES)
    return 0


if __name__ == "__main__":
    from coopskill_envs.core.cli import run_main

    run_main(main)
