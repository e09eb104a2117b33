"""Same machine, same seed: bit-identical results, in one process or two, on one torch thread or two.

Rollouts: ``tests/test_env_contract.py`` (same seed twice, and in another process) and
``tests/test_vector.py`` (one stepping thread against two). Here the trained weights: a seeded
training run of the skill trainer and of the hierarchy gives the same bits twice in one process,
in a child process, and whatever the caller's torch thread count (each trainer sets its own
``threads``); the hierarchy's ``threads=2`` gives the same bits as 1 as well. Not every kernel is
thread-count-free: a bare `SkillAgent.update` on two threads differs from one thread by one
float32 ulp in one critic weight (measured), which is why the trainers own their thread count.
"""

from __future__ import annotations

import hashlib
import io
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest
import torch
from digests import trainer_digest
from helpers import LinearPrimitive

TESTS = Path(__file__).resolve().parent


@pytest.fixture
def torch_threads():
    previous = torch.get_num_threads()
    yield torch.set_num_threads
    torch.set_num_threads(previous)


def _child(code: str) -> str:
    script = f"import sys; sys.path.insert(0, {str(TESTS)!r})\n" + textwrap.dedent(code)
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True,
                            timeout=300, cwd=TESTS.parent)
    return result.stdout.strip().splitlines()[-1]


def test_skill_training_is_bit_identical_twice_in_another_process_and_on_two_threads(tmp_path, torch_threads):
    torch_threads(1)
    first = trainer_digest(tmp_path / "a")
    assert trainer_digest(tmp_path / "b") == first
    torch_threads(2)
    assert trainer_digest(tmp_path / "c") == first
    child = _child(f"""
        from digests import trainer_digest
        print(trainer_digest({str(tmp_path / "d")!r}))
    """)
    assert child == first


def hier_her_digest(out: Path, **overrides) -> str:
    """SHA-256 of the policy weights after a tiny seeded hierarchy run over a stand-in primitive."""
    from baselines import hier_her

    config = hier_her.HierHerConfig(out=out, env_steps=150, learning_starts=500, eval_freq=1500,
                                    eval_episodes=1,
                                    batch_size=32, max_cycles=50, hidden_size=32, checkpoint_every=0,
                                    progress=False, env_process=False, eval_process=False,
                                    # fp32 on every CPU: on AMX (bf16 auto) the tile GEMMs were not
                                    # measured against a second thread, so the claim is fp32's.
                                    bf16="off", **overrides)
    hier_her.train(config, primitives=LinearPrimitive())
    with zipfile.ZipFile(config.run_dir / "model.zip") as archive:
        tensors = torch.load(io.BytesIO(archive.read("policy.pth")), weights_only=True)
    sha = hashlib.sha256()
    for name, value in sorted(tensors.items()):
        sha.update(name.encode())
        sha.update(value.numpy().tobytes())
    return sha.hexdigest()


def test_hierarchy_training_is_bit_identical_twice_in_another_process_and_on_two_threads(tmp_path,
                                                                                        torch_threads):
    first = hier_her_digest(tmp_path / "a")
    assert hier_her_digest(tmp_path / "b") == first
    torch_threads(2)
    assert hier_her_digest(tmp_path / "c") == first
    assert hier_her_digest(tmp_path / "d", threads=2) == first
    child = _child(f"""
        from pathlib import Path
        from test_determinism import hier_her_digest
        print(hier_her_digest(Path({str(tmp_path / "e")!r})))
    """)
    assert child == first
