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
which stay for one version as deprecated aliases: :func:`rename_deprecated_flags` rewrites those of
the same unit before the parser reads ``argv``, and :func:`warn_deprecated` is the warning, for a
config that converts an old unit itself.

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
    # Warnings (a deprecated flag's) are held and shown on their own lines after the block, not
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


# --- deprecated flags ------------------------------------------------------------------------------
#: When the deprecated aliases of docs/index.md "Command-line vocabulary" go.
DEPRECATED_UNTIL = "the next version"


def warn_deprecated(old: str, new: str, *, note: str = "") -> None:
    """A `FutureWarning` (shown by default, once per message) that flag ``old`` is an alias of
    ``new`` until `DEPRECATED_UNTIL`; ``note`` says how the value is converted, where it is."""
    warnings.warn(f"{old} is deprecated and goes in {DEPRECATED_UNTIL}: use {new}{note}",
                  FutureWarning, stacklevel=3)


def rename_deprecated_flags(argv: Sequence[str], renames: Mapping[str, str]) -> list[str]:
    """``argv`` with each deprecated flag of ``renames`` (old -> new, the same unit) replaced by
    its new name, in both ``--old VALUE`` and ``--old=VALUE`` forms, warning once per flag
    (`warn_deprecated`); everything else unchanged. For a command's parser to read."""
    out = []
    for arg in argv:
        name, eq, value = arg.partition("=")
        if name in renames and arg.startswith("--"):
            warn_deprecated(name, renames[name])
            arg = renames[name] + eq + value
        out.append(arg)
    return out
