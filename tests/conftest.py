"""Shared fixtures. Headless rendering is chosen here, never in library code."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])

import pytest  # noqa: E402

import coopskill_envs  # noqa: E402

ENV_NAMES = coopskill_envs.list_envs()


@pytest.fixture(params=ENV_NAMES)
def env_module(request):
    """The versioned module of every registered task."""
    return coopskill_envs.load_env_module(request.param)


@pytest.fixture
def parallel_env(env_module):
    env = env_module.parallel_env()
    yield env
    env.close()
