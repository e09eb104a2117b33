"""Write docs/envs/<task>.md from each task module's docstring, the single source of the env card.

    python scripts/build_env_cards.py          # rewrite the cards
    python scripts/build_env_cards.py --check  # exit 1 if a card is out of date (used by the tests)
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
from pathlib import Path

import coopskill_envs
from coopskill_envs.core.cli import run_main, usage_errors_on_one_line

DOCS = Path(__file__).resolve().parent.parent / "docs" / "envs"


def card_text(env_name: str) -> tuple[Path, str]:
    shim = coopskill_envs.load_env_module(env_name)
    task_module = importlib.import_module(inspect.getmodule(shim.raw_env()).__name__)
    task = task_module.__name__.rpartition(".")[2]
    body = inspect.cleandoc(task_module.__doc__)
    header = (
        f"# `{env_name}`\n\n"
        f"<!-- generated from {task_module.__name__}'s docstring by scripts/build_env_cards.py -->\n\n"
        f"`from coopskill_envs import {env_name}`\n\n"
    )
    return DOCS / f"{task}.md", header + body + "\n"


@dataclasses.dataclass
class BuildEnvCardsConfig:
    """Whether to write the cards or check them."""

    check: bool = False
    """only check that the cards are current, write nothing (exit status 1 if one is not)"""


def main(argv: list[str] | None = None) -> int:
    import tyro

    with usage_errors_on_one_line():
        args = tyro.cli(BuildEnvCardsConfig, args=argv, description=__doc__,
                        prog="python scripts/build_env_cards.py", config=(tyro.conf.FlagCreatePairsOff,))
    stale = []
    for name in coopskill_envs.list_envs():
        path, text = card_text(name)
        if args.check:
            if not path.exists() or path.read_text() != text:
                stale.append(str(path))
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
            print(f"wrote {path}")
    if stale:
        print("stale env cards (run python scripts/build_env_cards.py): " + ", ".join(stale))
        return 1
    return 0


if __name__ == "__main__":
    run_main(main)
