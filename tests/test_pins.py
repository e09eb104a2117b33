"""The platform rule of the exact pins: a pin applies only where it was recorded."""

from __future__ import annotations

import re

import pins
import pytest


def test_every_entry_names_its_platform_and_holds_digests():
    entries = pins.load_pins()
    assert entries
    for entry in entries:
        assert {"cpu", "mujoco"} <= set(entry["platform"]), entry["platform"]
        assert entry["recorded"]
        for kind in pins.KINDS:
            for case, digest in entry.get(kind, {}).items():
                assert re.fullmatch(r"[0-9a-f]{64}", digest), (kind, case)


def test_an_entry_matches_only_where_every_key_it_names_is_equal():
    here = {"cpu": "A", "mujoco": "4.2.0", "numpy": "2.4.6"}
    assert pins.matches({"cpu": "A", "mujoco": "4.2.0"}, here)
    assert not pins.matches({"cpu": "A", "mujoco": "4.0.1"}, here)
    assert not pins.matches({"cpu": "A", "torch": "2.13.0+cpu"}, {"cpu": "A"})


def test_another_platform_skips_and_says_so(monkeypatch):
    other = {**pins.platform_fingerprint(), "cpu": "a CPU nobody recorded on"}
    monkeypatch.setattr(pins, "platform_fingerprint", lambda: other)
    assert pins.exact_pin("rollouts", "two_ant_reach_v0") is None
    with pytest.raises(pytest.skip.Exception,
                       match="no exact rollouts pin .*tests/test_cross_cpu.py compares"):
        pins.require_exact_pin("rollouts", "two_ant_reach_v0")


def test_an_unknown_kind_is_refused():
    with pytest.raises(ValueError, match="kind must be one of"):
        pins.exact_pin("weights", "metra")


def test_this_platform_line_names_cpu_and_versions():
    line = pins.platform_line()
    fingerprint = pins.platform_fingerprint()
    assert str(fingerprint["cpu"]) in line and f"mujoco {fingerprint['mujoco']}" in line
