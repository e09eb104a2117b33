"""Training progress a person can follow: a bar in a terminal, plain lines in a log file.

`TrainingProgress` is an SB3 callback that counts in the trainer's own unit (hier_her's skill
choices, flat_marl's team steps, not SB3's agent transitions). In a terminal it draws a tqdm bar
with the last evaluation's success rate, and says "evaluating" while the final evaluation runs.
When stdout is not a terminal (a log file, a pipe) a bar would only be written once, at the end,
so it prints a plain line every ``log_every_s`` seconds and after each evaluation::

    hier_her: 4500/15000 steps (30%), 31.2 steps/s, last success rate 0.45 (at 3000), ETA 5m36s
"""

from __future__ import annotations

import sys
import time
from typing import Any, TextIO

from stable_baselines3.common.callbacks import BaseCallback


def _duration(seconds: float) -> str:
    seconds = int(round(seconds))
    if seconds >= 3600:
        return f"{seconds // 3600}h{seconds % 3600 // 60:02d}m"
    return f"{seconds // 60}m{seconds % 60:02d}s" if seconds >= 60 else f"{seconds}s"


class TrainingProgress(BaseCallback):
    """A progress bar or periodic log lines; see the module docstring.

    Args:
        name: what the lines start with (the method).
        total: steps to train, in the trainer's unit.
        units_per_call: trainer steps per callback call (flat_marl: one per ``num_copies`` team
            steps; SB3 calls back once per step of all its sub-envs).
        rows: the evaluation callback's ``rows`` (read for the last success rate).
        row_step: the rows' column that counts in the trainer's unit.
        enabled: False shows nothing (``--no-progress``).
        log_every_s: seconds between plain lines when stdout is not a terminal.
        stream: where to write (default ``sys.stdout``); its ``isatty`` chooses bar or lines.
        done: steps already trained, in the trainer's unit (a resumed run's start).
    """

    def __init__(self, name: str, *, total: int, units_per_call: float = 1.0,
                 rows: list[dict[str, Any]], row_step: str = "timesteps", enabled: bool = True,
                 log_every_s: float = 60.0,
                 stream: TextIO | None = None, done: float = 0.0) -> None:
        super().__init__()
        self.name, self.total, self.units_per_call, self.rows = name, total, units_per_call, rows
        self.row_step, self.enabled, self.log_every_s = row_step, enabled, log_every_s
        self.stream = sys.stdout if stream is None else stream
        self.terminal = bool(getattr(self.stream, "isatty", lambda: False)())
        self.bar = None
        self.done = self._done_at_start = float(done)
        self._start = self._last_line = 0.0
        self._rows_seen = 0

    def _on_training_start(self) -> None:
        self._start = self._last_line = time.perf_counter()
        if self.enabled and self.terminal:
            from tqdm import tqdm

            self.bar = tqdm(total=self.total, unit="step", file=self.stream, dynamic_ncols=True,
                            desc=self.name)

    def _on_step(self) -> bool:
        self.done += self.units_per_call
        if not self.enabled:
            return True
        new_eval = len(self.rows) != self._rows_seen
        self._rows_seen = len(self.rows)
        if self.bar is not None:
            self.bar.update(round(self.done) - self.bar.n)
            if new_eval:
                self.bar.set_postfix(success=f"{self.rows[-1]['success_rate']:.2f}", refresh=False)
        elif new_eval or time.perf_counter() - self._last_line >= self.log_every_s:
            self._line()
        return True

    def _on_training_end(self) -> None:
        """Called before the final evaluation (this callback comes first in the list)."""
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.update(self.total - self.bar.n)
            self.bar.set_description(f"{self.name}: evaluating the final policy")
            self.bar.refresh()
        else:
            self._line()
            print(f"{self.name}: training done, evaluating the final policy", file=self.stream, flush=True)

    def close(self) -> None:
        """After training and the final evaluation: close the bar, or write the last line."""
        if not self.enabled:
            return
        if self.bar is not None:
            if self.rows:
                self.bar.set_postfix(success=f"{self.rows[-1]['success_rate']:.2f}", refresh=False)
            self.bar.set_description(self.name)
            self.bar.close()
            self.bar = None
        elif self.rows:
            print(f"{self.name}: final success rate {self.rows[-1]['success_rate']:.2f} after "
                  f"{_duration(time.perf_counter() - self._start)}", file=self.stream, flush=True)

    def _line(self) -> None:
        self._last_line = now = time.perf_counter()
        elapsed = max(now - self._start, 1e-9)
        rate = (self.done - self._done_at_start) / elapsed
        eta = _duration((self.total - self.done) / rate) if rate > 0 else "?"
        last = (f"last success rate {self.rows[-1]['success_rate']:.2f} (at {self.rows[-1][self.row_step]})"
                if self.rows else "no evaluation yet")
        print(f"{self.name}: {round(self.done)}/{self.total} steps ({self.done / self.total:.0%}), "
              f"{rate:.1f} steps/s, {last}, ETA {eta}", file=self.stream, flush=True)
