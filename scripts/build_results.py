"""Build the results tables of README.md and docs/results.md from the stored run summaries.

    python scripts/build_results.py                         # rewrite both tables
    python scripts/build_results.py --check                 # exit 1 if a table is out of date (the tests)
    python scripts/build_results.py --store RUN_FOLDER ...  # copy finished runs into docs/runs/

Every run that a table counts keeps its ``summary.json`` (and ``curve.csv`` where it has one)
under ``docs/runs/<task>/<method>/s<seed>/`` (`stored_variant`: ``<method>+<primitive>`` for a
hierarchy over other primitives than its recipe's, ``+demos`` for a run that learned from
demonstrations), as the trainer wrote them (``--store`` copies them from a run folder,
``<out>/<method>/<task>_s<seed>``). A table row is one (task, method, budget, settings) over its
seeds: its figures are the summaries' evaluations on the 20 fixed evaluation seeds, of the last
model and (where the run kept one) of its best model on validation seeds, never typed in by hand,
with the number of demonstrations it learned from (0: sparse reward alone); its last cell links
the folder that holds them. The tables sit between ``<!-- results-table -->`` markers;
``tests/test_results_tables.py`` fails where a table differs from what its summaries give, or
cites a folder without a summary.
"""

from __future__ import annotations

import dataclasses
import json
import re
import shutil
import sys
from collections.abc import Iterable
from pathlib import Path

from coopskill_envs.core.cli import run_main, usage_errors_on_one_line
from coopskill_envs.core.files import atomic_path

ROOT = Path(__file__).resolve().parent.parent
RUNS = ROOT / "docs" / "runs"
#: The files a stored run keeps (a model or tensorboard log is not a figure: it stays behind).
STORED_FILES = ("summary.json", "curve.csv")
#: The documents whose tables this script writes, and the columns each shows.
README, RESULTS = ROOT / "README.md", ROOT / "docs" / "results.md"
MARKERS = ("<!-- results-table -->", "<!-- /results-table -->")
#: How a method's row names it: (what it is, what "success" counts). The hierarchy's success is
#: at the end of some skill interval, the flat methods' at some env step.
METHOD_LABELS = {
    "hier_her": "`hier_her` (SAC + HER over the skills)",
    "random_skills": "`random_skills` (the hierarchy's skills at random, no learning)",
    "flat_her": "`flat_her` (SAC + HER on the robots' own actions)",
    "flat_marl": "`flat_marl` (one shared PPO policy)",
    "mappo": "`mappo` (TorchRL)",
    "ippo": "`ippo` (TorchRL)",
}
#: Config fields that say where and how a run was watched, not what it learned: two runs that
#: differ only in these are seeds of one row.
BOOKKEEPING = {"seed", "out", "progress", "log_every_s", "checkpoint_every", "resume", "eval", "model",
               "video", "strip", "strip_frames", "threads", "device", "eval_process", "env_process",
               "run_dir", "validation_episodes"}


@dataclasses.dataclass(frozen=True)
class Run:
    """One stored run: its folder and its summary."""

    folder: Path
    summary: dict

    @property
    def task(self) -> str:
        return self.summary["task"]

    @property
    def method(self) -> str:
        return self.summary["method"]

    @property
    def seed(self) -> int:
        return int(self.summary["seed"])

    @property
    def variant(self) -> str:
        """The folder of its method's runs: the method, ``+demos`` for a run that learned from
        demonstrations (one stored run per seed of each)."""
        return stored_variant(self.summary)

    @property
    def demos(self) -> int:
        """How many demonstrations the run learned from (0: sparse reward alone)."""
        return int((self.summary.get("demos") or {}).get("count", 0))

    @property
    def budget(self) -> int:
        return int(self.summary.get("low_level_steps", 0))

    def settings(self) -> tuple:
        """The config values that make a run what it is (all but `BOOKKEEPING`), as a key."""
        config = self.summary.get("config", {})
        # A field set to None and a field the run's version did not have yet say the same; and
        # ``step_unit`` was retired when every count became env steps, what a run without it counts.
        return tuple(sorted((k, json.dumps(v)) for k, v in config.items() if k not in BOOKKEEPING
                            and v is not None and (k, v) != ("step_unit", "env_steps")))


def stored_variant(summary: dict) -> str:
    """The folder of a run's method under its task: ``<method>``, then ``+<primitive>`` for a
    hierarchy over other primitives than its task's recipe (``+arm_speed``), and ``+demos`` where it
    learned from demonstrations (its summary's ``demos``)."""
    variant = summary["method"]
    primitives = summary.get("config", {}).get("primitives")
    if summary["method"] == "hier_her" and primitives is not None:
        from baselines.hier_her import HierHerConfig

        if primitives != HierHerConfig.for_task(summary["task"]).primitives:
            variant += f"+{Path(primitives).stem}"
    return variant + ("+demos" if summary.get("demos") else "")


def load_runs(root: Path = RUNS) -> list[Run]:
    """Every stored run under ``root`` (``<task>/<method>/s<seed>/summary.json``), checked: a
    summary must name its task, method and seed as its folder does, and its machine."""
    runs = []
    for path in sorted(root.glob("*/*/s*/summary.json")):
        try:
            summary = json.loads(path.read_text())
        except ValueError as error:
            raise ValueError(f"{path}: not a readable summary ({error})") from error
        run = Run(path.parent, summary)
        expected = (path.parts[-4], path.parts[-3], path.parts[-2])
        given = (run.task, run.variant, f"s{run.seed}")
        if given != expected:
            raise ValueError(f"{path}: holds task, method, seed {given}, its folder says {expected}")
        if not summary.get("machine"):
            raise ValueError(f"{path}: no machine line")
        runs.append(run)
    return runs


def rows(runs: Iterable[Run]) -> list[list[Run]]:
    """The runs grouped into table rows: one task, method, budget and settings; seeds in order."""
    groups: dict[tuple, list[Run]] = {}
    for run in runs:
        groups.setdefault((run.task, run.method, run.budget, run.settings()), []).append(run)
    methods = list(METHOD_LABELS)

    def order(group: list[Run]) -> tuple:
        method = group[0].method
        return group[0].task, methods.index(method) if method in methods else len(methods), group[0].budget

    return [sorted(group, key=lambda r: r.seed) for group in sorted(groups.values(), key=order)]


def _figures(values: list[float | None]) -> str:
    if any(v is None for v in values):
        return ""
    text = ", ".join(f"{v:.2f}" for v in values)
    return f"{text} (mean {sum(values) / len(values):.2f})" if len(values) > 1 else text


def _label(group: list[Run]) -> str:
    method = group[0].method
    label = METHOD_LABELS.get(method, f"`{method}`")
    variant = stored_variant(group[0].summary).removeprefix(method).removesuffix("+demos")
    if variant:
        label += f", over `{variant.removeprefix('+')}`"
    if method == "hier_her" and _is_task_default(group[0]):
        label += ", the task's default command"
        if group[0].task == "two_ant_reach_v0":
            label += " (the main job)"
    return label


def _is_task_default(run: Run) -> bool:
    """Whether the run's config is its task's recipe (`HierHerConfig.for_task`) but bookkeeping."""
    from baselines.hier_her import HierHerConfig
    from baselines.run.files import config_values

    default = config_values(HierHerConfig.for_task(run.task))
    config = run.summary.get("config", {})
    # A field the summary lacks came after the run (the demonstrations' settings, say): the run
    # had none of it.
    return all(json.dumps(config[k]) == json.dumps(v) for k, v in default.items()
               if k not in BOOKKEEPING and k in config)


def _link(group: list[Run], document: Path) -> str:
    """The row's folder, ``<task>/<method>/`` under docs/runs/, as a link from ``document``."""
    runs = RUNS.relative_to(ROOT) if document == README else RUNS.relative_to(document.parent)
    folder = (runs / group[0].task / group[0].variant).as_posix()
    return f"[{len(group)} {'summary' if len(group) == 1 else 'summaries'}]({folder}/)"


def _machines(group: list[Run]) -> str:
    machines = sorted({r.summary["machine"].split(" (")[0] for r in group})
    return ", ".join(machines)


def table(runs: list[Run], document: Path) -> str:
    """The Markdown table of ``runs`` for ``document`` (README.md: the short one)."""
    full = document == RESULTS
    header = ["task", "method", "demos", "env steps", "seeds", "success", "best on validation",
              "cooperative success"]
    if full:
        header += ["at any env step", "at episode end", "wall time (s)", "machine"]
    header.append("runs")
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for group in rows(runs):
        evals = [r.summary["final_eval"] for r in group]
        best = [r.summary.get("best_eval", {}).get("success_rate") for r in group]
        cells = [f"`{group[0].task}`", _label(group), str(group[0].demos),
                 f"{group[0].budget:,}" if group[0].budget else "none",
                 ", ".join(str(r.seed) for r in group),
                 _figures([e["success_rate"] for e in evals]), _figures(best) or "-",
                 _figures([e.get("cooperative_success_rate") for e in evals])]
        if full:
            cells += [_figures([e.get("any_step_success_rate") for e in evals]),
                      _figures([e.get("final_success_rate") for e in evals]),
                      ", ".join(f"{r.summary.get('wall_time_s', 0):.0f}" for r in group), _machines(group)]
        cells.append(_link(group, document))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def with_table(text: str, table_text: str, document: Path) -> str:
    start, end = MARKERS
    pattern = re.compile(re.escape(start) + r"\n.*?" + re.escape(end), re.S)
    if not pattern.search(text):
        raise ValueError(f"{document}: no {start} ... {end} block for the results table")
    return pattern.sub(lambda _: f"{start}\n{table_text}\n{end}", text, count=1)


def cited_folders(text: str, document: Path) -> list[Path]:
    """The run folders that ``text``'s results table links."""
    start, end = MARKERS
    block = text[text.index(start):text.index(end)]
    return [(document.parent / link).resolve() for link in re.findall(r"\]\(([^)]*runs/[^)]*)\)", block)]


def build(*, check: bool) -> int:
    runs = load_runs()
    stale = []
    for document in (README, RESULTS):
        text = document.read_text()
        new = with_table(text, table(runs, document), document)
        if new != text:
            stale.append(document)
            if not check:
                with atomic_path(document) as temp:
                    temp.write_text(new)
    for document in stale:
        print(f"{'out of date' if check else 'wrote'}: {document.relative_to(ROOT)}")
    return 1 if check and stale else 0


def store(folders: list[Path], root: Path = RUNS) -> None:
    """Copy each finished run's `STORED_FILES` into ``root/<task>/<method>/s<seed>/`` (``root``:
    docs/runs/); a stored run of other settings in that folder is refused, not replaced."""
    for folder in folders:
        summary_path = Path(folder) / "summary.json"
        if not summary_path.is_file():
            raise ValueError(f"--store: no summary.json in {folder} (an unfinished run?)")
        summary = json.loads(summary_path.read_text())
        target = root / summary["task"] / stored_variant(summary) / f"s{summary['seed']}"
        stored = target / "summary.json"
        if stored.is_file():
            old = Run(target, json.loads(stored.read_text()))
            if (old.budget, old.settings()) != (Run(target, summary).budget, Run(target, summary).settings()):
                raise ValueError(f"--store: {stored} holds a run of other settings or budget; the layout "
                                 f"<task>/<method>/s<seed> keeps one per seed, so it is not replaced")
        target.mkdir(parents=True, exist_ok=True)
        for name in STORED_FILES:
            if (Path(folder) / name).is_file():
                shutil.copyfile(Path(folder) / name, target / name)
        print(f"stored {folder} as {target}")


@dataclasses.dataclass
class BuildConfig:
    """Rebuild, check or feed the results tables."""

    check: bool = False
    """only check that the tables are current, write nothing (exit status 1 if one is not)"""
    store: list[Path] = dataclasses.field(default_factory=list)
    """finished run folders to copy into docs/runs/ first"""


def main(argv: list[str] | None = None) -> int:
    import tyro

    with usage_errors_on_one_line():
        args = tyro.cli(BuildConfig, args=argv, description=__doc__, prog="python scripts/build_results.py")
    if args.store:
        store(args.store)
    return build(check=args.check)


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    run_main(main)
