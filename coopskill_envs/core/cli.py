"""How every command-line entry point of the project reports a user's mistake.

A bad input (a missing file, a model of another task, a flag value out of range) raises a
`ValueError` or `TypeError` subclass, or a `FileNotFoundError`-like `OSError`, somewhere below the
entry point. :func:`run_main` turns it into one line on stderr, ``error: <message>``, and exit
status 2 (the status argparse and tyro use for their own argument errors), instead of a chained
traceback. ``--debug`` anywhere on the command line, or ``COOPSKILL_DEBUG=1`` in the environment,
lets the exception through with its full traceback. Any other exception is a bug and always
shows its traceback.

    def main() -> None:
        with usage_errors_on_one_line():
            config = tyro.cli(Config)        # or parser.parse_args()
        ...

    if __name__ == "__main__":
        run_main(main)

:func:`usage_errors_on_one_line` does the same for the parser's own errors (an unknown flag, a
value of the wrong type, a config's ``__post_init__`` refusing a value), which argparse prints
after the usage and tyro in a box of several lines.

The shared flags of every command (docs/index.md "Command-line vocabulary") replaced older names,
which are gone: :func:`check_retired_flags` refuses one before the parser reads ``argv``, with one
line naming its replacement (``error: --steps was removed; use --max-cycles``).

This module imports only the standard library, so that every package (`coopskill_envs`,
`primitives`, `baselines`) can use it.
"""

from __future__ import annotations

import contextlib
import importlib
import io
import os
import re
import sys
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence

#: Exceptions that mean "the input was wrong", not "the code is wrong".
USER_ERRORS: tuple[type[BaseException], ...] = (
    ValueError, TypeError, FileNotFoundError, IsADirectoryError, NotADirectoryError, PermissionError,
    FileExistsError,
)
#: Exit status of a user error (argparse's and tyro's for a bad argument).
USAGE_EXIT_STATUS = 2
DEBUG_FLAG = "--debug"
DEBUG_ENV = "COOPSKILL_DEBUG"


def _debug() -> bool:
    return DEBUG_FLAG in sys.argv[1:] or os.environ.get(DEBUG_ENV, "") not in ("", "0")


def error_line(error: BaseException) -> str:
    """``error: <message>`` on one line (a message's own line breaks become spaces)."""
    message = " ".join(str(error).split()) or type(error).__name__
    if isinstance(error, OSError) and error.filename is not None and str(error.filename) not in message:
        message = f"{message}: {error.filename}"
    return f"error: {message}"


def run_main(main: Callable[[], object]) -> None:
    """Call ``main()`` (which reads ``sys.argv``) and exit with its status, reporting user errors
    as one line with status 2; see the module docstring. ``--debug`` is removed from ``sys.argv``
    before ``main`` parses it."""
    debug = _debug()
    if debug:  # kept for usage_errors_on_one_line, which runs after the flag is gone from argv
        os.environ[DEBUG_ENV] = "1"
    sys.argv[1:] = [arg for arg in sys.argv[1:] if arg != DEBUG_FLAG]
    main = _importable(main)
    try:
        status = main()
    except USER_ERRORS as error:
        if debug:
            raise
        print(error_line(error), file=sys.stderr)
        sys.exit(USAGE_EXIT_STATUS)
    sys.exit(status if isinstance(status, int) else 0)


def _importable(main: Callable[[], object]) -> Callable[[], object]:
    """``main`` of the command's module imported under its own name, when ``python -m pkg.module``
    ran it as ``__main__``: what the command pickles (a trainer's config in its checkpoint) then
    refers to ``pkg.module``'s classes, which any other process can load, not ``__main__``'s."""
    if getattr(main, "__module__", None) != "__main__":
        return main
    spec = getattr(sys.modules["__main__"], "__spec__", None)
    if spec is None or spec.name == "__main__":  # a script run by its path has no importable name
        return main
    return getattr(importlib.import_module(spec.name), main.__name__)


_BOX_CHARACTERS = re.compile(r"\x1b\[[0-9;]*m|[\u2500-\u257f]")


def usage_message(text: str) -> str:
    """The message of a parser's error output, on one line: argparse's ``prog: error: ...`` line,
    or the rows of tyro's error box above its first rule (its help text is left out)."""
    lines = [line.rstrip() for line in text.splitlines() if line.strip()]
    for line in reversed(lines):
        _, sep, message = line.partition(": error: ")
        if sep:
            return message.strip()
    rows = []
    for line in lines:
        if re.fullmatch(r"\s*\u2502\s*\u2500+\s*\u2502\s*", line):  # a rule inside the box
            if rows:
                break
            continue
        row = _BOX_CHARACTERS.sub("", line).strip()
        if row and not line.lstrip().startswith(("\u256d", "\u2570")):  # the box's top and bottom
            rows.append(row)
    return " ".join(" ".join(rows).split()) or " ".join(text.split())


@contextlib.contextmanager
def usage_errors_on_one_line() -> Iterator[None]:
    """Around a command-line parser: if it exits with status 2, its error output (argparse's usage
    and message, tyro's box) becomes one ``error: <message>`` line; with ``--debug`` or
    ``COOPSKILL_DEBUG=1`` it is shown as the parser wrote it. Help (status 0) passes unchanged."""
    captured = io.StringIO()
    # Warnings are held and shown on their own lines after the block, not
    # folded into the error line.
    caught: list[warnings.WarningMessage] = []
    try:
        with warnings.catch_warnings(record=True) as caught, contextlib.redirect_stderr(captured):
            yield
    except SystemExit as exit_:
        _reemit(caught)
        text = captured.getvalue()
        if exit_.code == USAGE_EXIT_STATUS and text.strip() and not _debug():
            print(f"error: {usage_message(text)}", file=sys.stderr)
        else:
            sys.stderr.write(text)
        raise
    except BaseException:
        _reemit(caught)
        sys.stderr.write(captured.getvalue())
        raise
    _reemit(caught)
    sys.stderr.write(captured.getvalue())


def _reemit(caught: list[warnings.WarningMessage]) -> None:
    for warning in caught:
        warnings.warn_explicit(warning.message, warning.category, warning.filename, warning.lineno)


# --- retired flags -------------------------------------------------------------------------------
#: Flags removed from the commands (docs/index.md "Command-line vocabulary"), old -> what to give
#: instead; shared by every command that calls `check_retired_flags`. A command adds the flags whose
#: replacement is its own (``--steps`` meant an episode's length, env steps or gradient steps).
RETIRED_FLAGS: dict[str, str] = {
    "--lr": "--learning-rate", "--torch-threads": "--threads", "--progress-bar": "--progress",
    "--no-progress-bar": "--no-progress", "--net-width": "--hidden-size", "--net-depth": "--hidden-layers",
    "--env": "--task", "--envs": "--tasks", "--rounds": "--repeats", "--rollouts": "--episodes",
    "--episode-length": "--max-cycles", "--timesteps": "--env-steps (low-level env steps)",
    "--low-level-steps": "--env-steps", "--num-threads": "--step-threads", "--eval": "--model",
    "--run-dir": "--out (the run goes to OUT/<method>/<task>_s<seed>)",
    "--eval-every": "--eval-freq (env steps)", "--discount": "--gamma", "--num-epochs": "--n-epochs",
    "--copies": "--num-copies", "--iterations": "--env-steps (RLlib's iterations of train_batch_size)",
    "--skill-choices": "--env-steps (x 10, the skill interval)", "--size": "--width and --height",
    "--no-bf16": "--bf16 off", "--batch": "--batch-size",
}


class RetiredFlagError(ValueError):
    """A flag that was removed, with its replacement: ``--steps was removed; use --max-cycles``."""


def check_retired_flags(argv: Sequence[str], retired: Mapping[str, str] | None = None) -> list[str]:
    """``argv`` as a list, after checking that it gives none of the removed flags of
    `RETIRED_FLAGS` and the command's own ``retired`` (old -> replacement): a `RetiredFlagError`
    naming the first one found and what to give instead, which `run_main` prints on one line."""
    table = {**RETIRED_FLAGS, **(retired or {})}
    args = list(argv)
    for arg in args:
        if arg == "--":
            break
        name = arg.partition("=")[0].replace("_", "-")
        if arg.startswith("--") and name in table:
            raise RetiredFlagError(f"{name} was removed; use {table[name]}")
    return args
