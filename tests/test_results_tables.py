"""The results tables of README.md and docs/results.md are built from the stored run summaries
(``scripts/build_results.py``): a figure that differs from its summary, or a row that cites a folder
without one, fails here."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))

import build_results  # noqa: E402

import coopskill_envs  # noqa: E402


def test_the_tables_are_what_the_summaries_give():
    runs = build_results.load_runs()
    assert runs, "no stored run summary under docs/runs/"
    for document in (build_results.README, build_results.RESULTS):
        text = document.read_text()
        built = build_results.with_table(text, build_results.table(runs, document), document)
        assert built == text, (f"{document.name}'s results table is not what docs/runs/ gives: "
                               "run python scripts/build_results.py")


def test_every_cited_folder_holds_summaries():
    for document in (build_results.README, build_results.RESULTS):
        folders = build_results.cited_folders(document.read_text(), document)
        assert folders, document
        for folder in folders:
            assert list(folder.glob("s*/summary.json")), f"{document.name} cites {folder}, with no summary"


def test_every_current_task_has_a_stored_run():
    tasks = {run.task for run in build_results.load_runs()}
    assert set(coopskill_envs.list_envs()) <= tasks, sorted(set(coopskill_envs.list_envs()) - tasks)


def _copy(tmp_path) -> Path:
    shutil.copytree(build_results.RUNS, tmp_path / "runs")
    return tmp_path / "runs"


def test_a_changed_figure_changes_the_table(tmp_path):
    """A summary edited by hand shows in the table (so a table edited by hand fails the check)."""
    runs_dir = _copy(tmp_path)
    path = sorted(runs_dir.glob("*/*/s*/summary.json"))[0]
    before = build_results.table(build_results.load_runs(runs_dir), build_results.README)
    summary = json.loads(path.read_text())
    summary["final_eval"]["success_rate"] = 0.123
    path.write_text(json.dumps(summary))
    after = build_results.table(build_results.load_runs(runs_dir), build_results.README)
    assert after != before and "0.12" in after


def test_a_summary_in_the_wrong_folder_or_without_its_machine_is_refused(tmp_path):
    runs_dir = _copy(tmp_path)
    path = sorted(runs_dir.glob("*/*/s*/summary.json"))[0]
    summary = json.loads(path.read_text())
    moved = runs_dir / summary["task"] / summary["method"] / "s99"
    moved.mkdir()
    (moved / "summary.json").write_text(json.dumps(summary))
    with pytest.raises(ValueError, match="its folder says"):
        build_results.load_runs(runs_dir)
    shutil.rmtree(moved)
    path.write_text(json.dumps({k: v for k, v in summary.items() if k != "machine"}))
    with pytest.raises(ValueError, match="no machine line"):
        build_results.load_runs(runs_dir)


def test_a_table_without_its_markers_is_refused():
    with pytest.raises(ValueError, match="results-table"):
        build_results.with_table("no table here", "| a |", build_results.README)


def test_storing_a_run_of_other_settings_over_a_stored_one_is_refused(tmp_path):
    runs_dir = _copy(tmp_path)
    stored = sorted(runs_dir.glob("two_ant_reach_v0/hier_her/s0/summary.json"))[0]
    summary = json.loads(stored.read_text())
    run = tmp_path / "new_run"
    run.mkdir()
    (run / "summary.json").write_text(json.dumps(summary))
    build_results.store([run], root=runs_dir)  # the same run again: kept
    summary["config"]["learning_rate"] = 0.5
    (run / "summary.json").write_text(json.dumps(summary))
    with pytest.raises(ValueError, match="other settings"):
        build_results.store([run], root=runs_dir)
    assert json.loads(stored.read_text())["config"]["learning_rate"] != 0.5
