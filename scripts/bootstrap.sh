#!/usr/bin/env bash
# Set up a fresh machine for coopskill-envs: system libraries for headless rendering, a virtual
# environment in .venv, the CPU build of PyTorch, then the package with the extras asked for.
#
#   bash scripts/bootstrap.sh            # envs only
#   bash scripts/bootstrap.sh train      # + trainers (torch, SB3, tensorboard, ...)
#   bash scripts/bootstrap.sh test       # + trainers + test tools + RLlib + TorchRL (all CI tests)
set -euo pipefail
cd "$(dirname "$0")/.."
profile="${1:-core}"
case "$profile" in
  core) extras="" ;;
  train) extras="[train]" ;;
  test) extras="[train,test,rllib,torchrl]" ;;
  *) echo "usage: bash scripts/bootstrap.sh [core|train|test], got '$profile'" >&2; exit 2 ;;
esac

# EGL (Mesa) lets MuJoCo render without a display; skip when present or when apt is unavailable.
egl_packages=(libegl1 libegl-mesa0 libgl1-mesa-dri libglx-mesa0)
if command -v apt-get >/dev/null 2>&1 && ! dpkg -s "${egl_packages[@]}" >/dev/null 2>&1; then
  if [ "$(id -u)" = 0 ]; then
    apt-get update -qq && apt-get install -y -qq "${egl_packages[@]}"
  else
    echo "note: install ${egl_packages[*]} for headless rendering (needs root)" >&2
  fi
fi

python3 -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
if [ "$profile" != core ]; then
  # The CPU wheel first: a bare torch requirement would otherwise pull a multi-GB CUDA build.
  .venv/bin/python -m pip install -q "torch==2.13.0"
fi
.venv/bin/python -m pip install -q -e ".${extras}"
echo "coopskill-envs installed in .venv (profile: $profile)"
