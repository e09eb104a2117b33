"""Write docs/envs/<task>.md from each task module's docstring, the single source of the env card.

    python scripts/build_env_cards.py          # rewrite the cards
    python scripts/build_env_cards.py --check  # exit 1 if a card is out of date (used by the tests)

Where the task class declares its arguments (``arguments=`` in its class statement, a
`~coopskill_envs.core.task_arguments.TaskArguments` dataclass), the card's Arguments table is made
from that dataclass's fields: one row per field, with its name, its default and the docstring under
it as its meaning. The table goes after the first paragraph of the docstring's ``## Arguments``
section, which must name the dataclass (in backticks); the rest of that section (notes) follows
the table. A task without an arguments dataclass keeps the table its docstring writes.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
from pathlib import Path

import coopskill_envs
from coopskill_envs.core.cli import run_main, usage_errors_on_one_line
from coopskill_envs.core.task_arguments import TaskArguments, argument_fields, field_docs

DOCS = Path(__file__).resolve().parent.parent / "docs" / "envs"


def card_text(env_name: str) -> tuple[Path, str]:
    task_class = coopskill_envs.task_class(env_name)
    task_module = importlib.import_module(task_class.__module__)
    task = task_module.__name__.rpartition(".")[2]
    body = inspect.cleandoc(task_module.__doc__)
    if task_class.Arguments is not None:
        body = with_arguments_table(body, task_class.Arguments)
    header = (
        f"# `{env_name}`\n\n"
        f"<!-- generated from {task_module.__name__}'s docstring by scripts/build_env_cards.py -->\n\n"
        f"`from coopskill_envs import {env_name}`\n\n"
    )
    return DOCS / f"{task}.md", header + body + "\n"


def arguments_table(arguments: type[TaskArguments]) -> str:
    """The Markdown table of an arguments dataclass: name, default and meaning of every field."""
    docs = field_docs(arguments)
    rows = ["| argument | default | meaning |", "|---|---|---|"]
    for field in argument_fields(arguments):
        if field.name not in docs:
            raise ValueError(f"{arguments.__name__}.{field.name} has no docstring (its meaning in the card)")
        default = f'`"{field.default}"`' if isinstance(field.default, str) else repr(field.default)
        rows.append(f"| `{field.name}` | {default} | {docs[field.name]} |")
    return "\n".join(rows)


def with_arguments_table(body: str, arguments: type[TaskArguments]) -> str:
    """``body`` with the table of ``arguments`` after the first paragraph of its Arguments section."""
    heading = "## Arguments\n"
    start = body.index(heading) + len(heading)
    end = body.find("\n\n", start)
    end = len(body) if end < 0 else end
    if f"`{arguments.__name__}`" not in body[start:end]:
        raise ValueError(
            f"the first paragraph of the Arguments section must name `{arguments.__name__}`, got "
            f"{body[start:end]!r}"
        )
    return body[:end] + "\n\n" + arguments_table(arguments) + body[end:]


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
