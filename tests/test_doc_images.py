"""The committed env pictures of docs/ are what their documented commands render now.

Each env picture is drawn again from the physics states its command recorded
(``docs/images/states``), so the check holds on any CPU: only rendering is re-run, and a changed
camera, goal, model or colour still fails it (a changed dynamics fails the rollout checks).
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def build_docs():
    spec = importlib.util.spec_from_file_location("build_docs", ROOT / "scripts" / "build_docs.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["build_docs"] = module
    spec.loader.exec_module(module)
    return module


def test_committed_env_images_are_current(build_docs):
    images = [image for image in build_docs.doc_images() if image.group == "envs"]
    assert {image.name for image in images} >= {"two_ant_bar_push_strip.png", "two_ant_reach_strip.png"}
    assert build_docs.check(images) == []


def test_every_env_picture_is_drawn_from_recorded_states(build_docs):
    for image in build_docs.doc_images():
        if image.group == "envs":
            assert image.states and (build_docs.IMAGES / image.states_name).exists(), image.name


def test_a_changed_scene_is_caught(build_docs, tmp_path):
    from coopskill_envs.play import SceneStates, render_scene_states, write_png

    image = next(image for image in build_docs.doc_images() if image.name == "two_ant_reach_strip.png")
    states = SceneStates.load(build_docs.IMAGES / image.states_name)
    # Another reset seed puts the two goal markers elsewhere; the ants stand where they stood.
    write_png(render_scene_states(states, seed=states.seed + 1), tmp_path / "moved_goals.png")
    assert "changed" in build_docs.difference(build_docs.IMAGES / image.name, tmp_path / "moved_goals.png")


def test_corrupt_states_are_refused(tmp_path):
    from coopskill_envs.play import SceneStates

    broken = tmp_path / "broken.npz"
    broken.write_bytes(b"not an npz")
    with pytest.raises(ValueError, match="broken.npz"):
        SceneStates.load(broken)
    np.savez(tmp_path / "partial.npz", qpos=np.zeros((1, 3)))
    with pytest.raises(ValueError, match="lacks"):
        SceneStates.load(tmp_path / "partial.npz")


def test_difference_flags_a_changed_picture(build_docs, tmp_path):
    import imageio.v2 as imageio

    rng = np.random.default_rng(0)
    picture = rng.integers(0, 256, (40, 60, 3), dtype=np.uint8)
    same, noisy, other = tmp_path / "same.png", tmp_path / "noisy.png", tmp_path / "other.png"
    imageio.imwrite(same, picture)
    # Rendering noise: a few levels on some pixels passes.
    jitter = np.clip(picture.astype(int) + rng.integers(-2, 3, picture.shape), 0, 255).astype(np.uint8)
    imageio.imwrite(noisy, jitter)
    shifted = picture.copy()
    shifted[:, :20] = 255 - shifted[:, :20]
    imageio.imwrite(other, shifted)
    assert build_docs.difference(same, noisy) is None
    assert "changed" in build_docs.difference(same, other)
    assert build_docs.difference(tmp_path / "missing.png", same) == "no committed image"
