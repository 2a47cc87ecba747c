"""A sweep's progress on stderr, for `twolink sweep` and `sweep()`."""
from __future__ import annotations

import sys
import time

PROGRESS_EVERY = 30.0  # s between progress lines at the most (and every 10 % of the points)


class Progress:
    """Done, failed, rate and time left on stderr: a bar on a terminal, else a line every 10 % or 30 s."""

    def __init__(self, total: int, bar: bool, quiet: bool = False):
        self.total, self.done, self.failed = total, 0, 0
        self.quiet, self.start, self.last_line, self.last_tenth = quiet, time.monotonic(), time.monotonic(), 0
        self.bar = None
        if bar and not quiet:
            from tqdm import tqdm
            self.bar = tqdm(total=total, desc="sweep", unit="point", file=sys.stderr)

    def update(self, ok: bool):
        self.done, self.failed = self.done + 1, self.failed + (not ok)
        if self.bar is not None:
            self.bar.set_postfix(failed=self.failed, refresh=False)
            self.bar.update()
            return
        tenth, now = self.done * 10 // self.total, time.monotonic()
        if not self.quiet and (tenth > self.last_tenth or now - self.last_line >= PROGRESS_EVERY):
            self.last_tenth, self.last_line = tenth, now
            rate = self.done / max(now - self.start, 1e-9)
            left = (self.total - self.done) / rate
            print(f"sweep: {self.done}/{self.total} points ({100 * self.done // self.total} %), {self.failed} failed, "
                  f"{rate:.3g} points/s, about {left:.0f} s left", file=sys.stderr, flush=True)

    def close(self):
        if self.bar is not None:
            self.bar.close()
