"""Progress of long runs on stderr: a bar with an ETA on a terminal (tqdm), plain lines
when stderr is not a terminal (logs, CI), nothing when quiet.

    with Progress("cases", total=12) as progress:
        for case in cases:
            progress.step(f"{case} (seed 1)")   # before the work of that step
"""

from __future__ import annotations

import sys
import time
from types import TracebackType
from typing import TextIO


class Progress:
    """Progress of ``total`` steps called ``what`` (module docstring). quiet: print nothing;
    stream: where to print (stderr); terminal: force the bar on or off (default: whether the
    stream is a terminal)."""

    def __init__(
        self,
        what: str,
        total: int,
        *,
        quiet: bool = False,
        stream: TextIO | None = None,
        terminal: bool | None = None,
    ) -> None:
        self.what, self.total, self.quiet = what, total, quiet
        self.stream = stream if stream is not None else sys.stderr
        self.terminal = self.stream.isatty() if terminal is None else terminal
        self.done = 0
        self.started = time.perf_counter()
        self._bar = None
        if not quiet and self.terminal:
            from tqdm import tqdm

            self._bar = tqdm(total=total, desc=what, unit="", file=self.stream, leave=True)

    def step(self, label: str = "") -> None:
        """Mark the start of the next step (``label`` says what it is)."""
        if self.quiet:
            return
        if self._bar is not None:
            if self.done:
                self._bar.update(1)
            self._bar.set_postfix_str(label)
        else:
            elapsed = time.perf_counter() - self.started
            print(
                f"{elapsed:7.1f} s  {self.what} [{self.done + 1}/{self.total}] {label}".rstrip(),
                file=self.stream,
                flush=True,
            )
        self.done += 1

    def update(self, done: int, label: str = "") -> None:
        """Set the count of finished steps to ``done`` (for work counted in many small steps,
        such as samples); plain lines are printed at every tenth of the total only."""
        if self.quiet or done <= self.done:
            return
        if self._bar is not None:
            self._bar.update(done - self.done)
            if label:
                self._bar.set_postfix_str(label)
        else:
            tenth = max(1, self.total // 10)
            if done // tenth > self.done // tenth or done == self.total:
                elapsed = time.perf_counter() - self.started
                line = f"{elapsed:7.1f} s  {self.what} {done}/{self.total} {label}".rstrip()
                print(line, file=self.stream, flush=True)
        self.done = done

    def close(self) -> None:
        if self._bar is not None:
            if self.done:
                self._bar.update(1)
            self._bar.close()
            self._bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        self.close()
