"""Exact digests, each keyed to the platform it was recorded on.

A SHA-256 of a seeded rollout or of a run of updates is the strongest regression check there is,
but it holds on one CPU and one build only: numpy, MuJoCo's libm calls and torch choose their
vector code per instruction set, and contacts amplify a last-bit difference. So every pin in
``tests/data/pins.json`` carries the platform it was recorded on, and a test compares against it
only where :func:`platform_fingerprint` matches every key the entry names (an entry that names
fewer keys, recorded before all were noted, matches more widely). Elsewhere the exact test skips
and says so, and the cross-CPU checks with a tolerance (`coopskill_envs.cross_cpu`,
``tests/test_skill_update_tolerance.py``) stand in.

    python tests/pins.py record   # add this platform's digests to tests/data/pins.json
    python tests/pins.py show     # this platform, and which entries match it
"""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path
from typing import Literal

from coopskill_envs.core.cli import run_main, usage_errors_on_one_line
from coopskill_envs.core.files import atomic_path
from coopskill_envs.core.machine import machine_line, platform_fingerprint

PINS_FILE = Path(__file__).resolve().parent / "data" / "pins.json"
#: The kinds of pinned digest, each a mapping from case name to SHA-256.
KINDS = ("rollouts", "skill_envs", "skill_updates")
#: What checks each kind on a platform without its exact pin (said in the skip's reason).
TOLERANCE_CHECKS = {
    "rollouts": "tests/test_cross_cpu.py compares the rollout within a tolerance",
    "skill_envs": "no tolerance check of its own: its robot's model and actuators are the tasks' ones, "
                  "which tests/test_cross_cpu.py checks within a tolerance",
    "skill_updates": "tests/test_skill_update_tolerance.py compares the updates within a tolerance",
}


def platform_line() -> str:
    """One line naming this platform, for test output (`coopskill_envs.core.machine.machine_line`)."""
    return machine_line()


def load_pins() -> list[dict]:
    with open(PINS_FILE) as f:
        return json.load(f)["entries"]


def matches(entry_platform: dict, fingerprint: dict) -> bool:
    return all(fingerprint.get(key) == value for key, value in entry_platform.items())


def exact_pin(kind: str, case: str) -> str | None:
    """The pinned digest of ``case`` recorded on this platform, or None where there is none."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {list(KINDS)}, got {kind!r}")
    fingerprint = platform_fingerprint()
    for entry in load_pins():
        if matches(entry["platform"], fingerprint) and case in entry.get(kind, {}):
            return entry[kind][case]
    return None


def require_exact_pin(kind: str, case: str) -> str:
    """:func:`exact_pin`, or a pytest skip that names this platform (never a failure)."""
    import pytest

    digest = exact_pin(kind, case)
    if digest is None:
        pytest.skip(f"no exact {kind} pin for {case!r} on this platform ({platform_line()}); "
                    f"{TOLERANCE_CHECKS[kind]}")
    return digest


def all_cases() -> dict[str, set[str]]:
    """Every case that some entry pins, by kind (the cases a new platform's record covers)."""
    cases: dict[str, set[str]] = {kind: set() for kind in KINDS}
    for entry in load_pins():
        for kind in KINDS:
            cases[kind] |= set(entry.get(kind, {}))
    return cases


def _today_and_commit() -> str:
    import datetime
    import subprocess

    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                            cwd=PINS_FILE.parent).stdout.strip() or "an unknown commit"
    return f"{datetime.date.today().isoformat()} at {commit}"


def record() -> dict:
    """This platform's digests of every pinned case, as a pins.json entry."""
    import digests

    cases = all_cases()
    entry = {"platform": platform_fingerprint(), "recorded": f"{_today_and_commit()}, {platform_line()}"}
    entry["rollouts"] = {case: digests.task_rollout_digest(case) for case in sorted(cases["rollouts"])}
    entry["skill_envs"] = {case: digests.skill_env_case_digest(case) for case in sorted(cases["skill_envs"])}
    entry["skill_updates"] = {case: digests.skill_update_case_digest(case)
                              for case in sorted(cases["skill_updates"])}
    return entry


@dataclasses.dataclass
class PinsConfig:
    """What to do with tests/data/pins.json."""

    command: Literal["record", "show"]
    """record: add this platform's digests (replacing its entry); show: this platform and its entries"""


def main(argv: list[str] | None = None) -> int:
    import tyro

    with usage_errors_on_one_line():
        args = tyro.cli(PinsConfig, args=argv, description=__doc__, prog="python tests/pins.py",
                        config=(tyro.conf.PositionalRequiredArgs,))
    if args.command == "show":
        print(platform_line())
        for entry in load_pins():
            print(("matches: " if matches(entry["platform"], platform_fingerprint()) else "other:   ")
                  + json.dumps(entry["platform"]))
        return 0
    entry = record()
    with open(PINS_FILE) as f:
        pins = json.load(f)
    pins["entries"] = [old for old in pins["entries"] if old["platform"] != entry["platform"]] + [entry]
    with atomic_path(PINS_FILE) as temp:
        temp.write_text(json.dumps(pins, indent=1) + "\n")
    print(f"recorded {sum(len(entry[kind]) for kind in KINDS)} digests for {platform_line()}")
    return 0

if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    run_main(main)
