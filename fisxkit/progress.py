"""Run progress: a tqdm bar on a terminal, plain lines otherwise (logs, CI). A long frame
shows its steps while it runs (at most every second on a terminal, every 30 s in a log)."""
from __future__ import annotations

import sys
import time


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

    def update(self, sim, frames, wall, steps, particles=None):
        s = sim.state
        rate = steps / wall if wall > 0 else 0.0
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
