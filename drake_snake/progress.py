"""A one-line progress display on stderr, shared by ``drake-snake bench`` and the demo runs.

The line is redrawn in place (carriage return) and is written only to a terminal:
when the stream is not a TTY (a pipe, a log file, a test's captured stderr) or the
display is disabled, nothing at all is written.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["Progress"]

#: the line is redrawn each time this fraction of a task more is done (and at its end)
REDRAW_FRACTION = 0.02


class Progress:
    """``[prefix 12.3 s] label: 40/100 (1.2 s)  detail`` on one redrawn terminal line.

    ``start(label, total)`` begins a task, ``step()`` / ``update(done)`` advance it,
    ``finish(summary)`` ends its line. ``percent=True`` shows ``done / total`` as a
    percentage (for a simulated time against its duration). Silent when ``enabled`` is
    false or ``stream`` (default ``sys.stderr``) is not a terminal.
    """

    def __init__(self, prefix: str, stream: TextIO | None = None, enabled: bool = True) -> None:
        self.prefix = str(prefix)
        self.stream = sys.stderr if stream is None else stream
        isatty = getattr(self.stream, "isatty", None)
        self.active = bool(enabled) and callable(isatty) and bool(isatty())
        self.t_start = time.perf_counter()
        self.label, self.percent = "", False
        self.total: float = 0
        self.done: float = 0
        self.t_task = self.t_start
        self._drawn: float | None = None

    def start(self, label: str, total: float, percent: bool = False) -> None:
        """Begin a task of ``total`` units (a count, or any positive number with percent)."""
        self.label, self.total, self.done, self.percent = str(label), total, 0, bool(percent)
        self.t_task = time.perf_counter()
        self._drawn = None
        self._draw("")

    def update(self, done: float, detail: str = "") -> None:
        """Set how much of the task is done; redrawn every few percent and at the end."""
        self.done = done
        if not self.active:
            return
        frac = self.fraction()
        if self._drawn is None or frac >= 1.0 or frac - self._drawn >= REDRAW_FRACTION:
            self._draw(detail)

    def step(self, k: float = 1, detail: str = "") -> None:
        """``k`` more units done."""
        self.update(self.done + k, detail)

    def finish(self, summary: str = "") -> None:
        """The task is complete: its line is drawn a last time and ended."""
        self.done = self.total
        self._draw(summary, final=True)

    def fraction(self) -> float:
        """How much of the current task is done, in [0, 1] (1 for an empty task)."""
        if not self.total or self.total <= 0:
            return 1.0
        return min(1.0, max(0.0, self.done / self.total))

    def text(self, detail: str = "") -> str:
        """The line as it is drawn (without the carriage return)."""
        now = time.perf_counter()
        if self.percent:
            count = f"{int(100.0 * self.fraction()):3d}%"
        else:
            count = f"{self.done}/{self.total}"
        out = f"[{self.prefix} {now - self.t_start:6.1f} s] {self.label}: {count}"
        out += f" ({now - self.t_task:.1f} s)"
        return out + (f"  {detail}" if detail else "")

    def _draw(self, detail: str, final: bool = False) -> None:
        if not self.active:
            return
        self._drawn = self.fraction()
        self.stream.write("\r\x1b[2K" + self.text(detail) + ("\n" if final else ""))
        self.stream.flush()
