"""Run progress: a tqdm bar on a terminal, plain lines otherwise (logs, CI). A long frame
shows its steps while it runs (at most every second on a terminal, every 30 s in a log).
steps/s is the recent rate: over the frames of the last ``WINDOW`` seconds (at least one)."""
from __future__ import annotations

import sys
import time
from collections import deque

WINDOW = 10.0  # seconds of wall time the steps/s figure covers


class Progress:
    def __init__(self, total, initial=0, stream=None):
        self.stream = stream or sys.stderr
        self.bar = None
        self.every = 30.0
        if self.stream.isatty():
            from tqdm import tqdm
            self.bar = tqdm(total=total, initial=initial, unit="frame", file=self.stream, dynamic_ncols=True)
            self.every = 1.0
        self.last = time.monotonic()
        self.recent = deque([(0.0, 0)])  # (wall, steps) at the end of recent frames

    def rate(self, wall, steps) -> float:
        """Steps per second over the frames that ended in the last WINDOW seconds."""
        self.recent.append((wall, steps))
        while len(self.recent) > 2 and wall - self.recent[1][0] >= WINDOW:
            self.recent.popleft()
        w0, s0 = self.recent[0]
        return (steps - s0) / (wall - w0) if wall > w0 else 0.0

    def update(self, sim, frames, wall, steps, particles=None):
        s = sim.state
        rate = self.rate(wall, steps)
        n = s.n if particles is None else particles
        info = f"t={s.time:.4g}s steps/s={rate:,.0f} particles={n} dt={sim.last_dt:.3g} ({sim.stepper.limit})"
        self.last = time.monotonic()
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix_str(info, refresh=False)
        else:
            print(f"frame {s.frame}/{frames} {info}", file=self.stream, flush=True)

    def step(self, sim):
        """Within a frame: say how far it has got, if nothing was said for a while."""
        now = time.monotonic()
        if now - self.last < self.every:
            return
        self.last = now
        info = f"frame {sim.state.frame + 1} in progress: {sim.steps_in_frame:,} steps, t={sim.state.time:.6g}s " \
               f"dt={sim.last_dt:.3g} ({sim.stepper.limit})"
        if self.bar is not None:
            self.bar.set_postfix_str(info)
        else:
            print(info, file=self.stream, flush=True)

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None
