"""The progress bar of long runs, on tqdm.

tqdm gives the rate, the ETA and the redraw throttling; it writes to stderr,
so results on stdout stay clean. Not on a terminal (a log file, CI) it
redraws rarely instead of every half second, so a log is not flooded.
"""

from __future__ import annotations

import sys

from tqdm import tqdm

# Seconds between redraws: on a terminal, and when stderr is a file or pipe.
REDRAW_TTY_S = 0.5
REDRAW_LOG_S = 30.0


class Progress:
    """A bar of `total` units (world-steps, frames, grid points) with ETA.

    Args:
        total: units of the whole job.
        done: units already done before this run (a resumed campaign).
        enabled: draw it (False: quiet mode; the counts are still kept).
        label: the bar's name.
    """

    def __init__(self, total: int, done: int = 0, enabled: bool = True, label: str = "mc"):
        self.total, self.done = int(total), int(done)
        tty = sys.stderr.isatty()
        self._bar = tqdm(
            total=self.total,
            initial=self.done,
            desc=label,
            disable=not enabled,
            file=sys.stderr,
            mininterval=REDRAW_TTY_S if tty else REDRAW_LOG_S,
            dynamic_ncols=tty,
            ascii=not tty,
            bar_format="{desc} |{bar:30}| {percentage:5.1f}%  ETA {remaining}  ",
            leave=True,
        )

    def add(self, k: int) -> None:
        """k more units done."""
        self.set(self.done + int(k))

    def set(self, done: int) -> None:
        """The units done so far (never moves back)."""
        done = min(max(int(done), self.done), self.total)
        if done > self.done:
            self._bar.update(done - self.done)
            self.done = done

    def close(self) -> None:
        self._bar.close()
