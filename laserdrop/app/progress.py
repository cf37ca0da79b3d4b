"""Terminal progress: simulated time, steps, steps per second, estimated time left.

On a terminal one line is redrawn in place; otherwise (a log file, CI) a plain line is printed at
most every ``interval`` seconds.
"""

from __future__ import annotations

import sys
import time


class Progress:
    def __init__(self, t_end: float, enabled: bool = True, stream=None, interval: float | None = None):
        self.t_end = t_end
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.interval = interval if interval is not None else (0.25 if self.tty else 10.0)
        self.t0 = time.perf_counter()
        self.last = -1e9
        self.drawn = False
        self.t_start, self.steps_start = 0.0, 0

    def resume(self, t: float, steps: int) -> None:
        """Continue from a checkpoint: rate and ETA count only what is computed after the resume."""
        self.t0 = time.perf_counter()
        self.t_start, self.steps_start = t, steps

    def update(self, t: float, steps: int) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self.last < self.interval:
            return
        self.last = now
        el = now - self.t0
        frac = min(max(t / self.t_end, 0.0), 1.0)
        done = (t - self.t_start) / self.t_end
        eta = el * (1 - frac) / done if done > 0 else float("nan")
        rate = (steps - self.steps_start) / el if el > 0 else 0.0
        bar = "#" * int(30 * frac)
        line = (f"[{bar:<30}] {100 * frac:5.1f}%  t={t * 1e9:9.3f} ns  step {steps:7d}  "
                f"{rate:7.1f} steps/s  ETA {eta:6.0f} s")
        if self.tty:
            self.stream.write("\r" + line)
            self.drawn = True
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled and self.tty and self.drawn:
            self.stream.write("\n")
            self.stream.flush()
