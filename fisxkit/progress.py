"""Run progress: a tqdm bar on a terminal, plain lines otherwise (logs, CI)."""
from __future__ import annotations

import sys


class Progress:
    def __init__(self, total, initial=0, stream=None):
        self.stream = stream or sys.stderr
        self.bar = None
        if self.stream.isatty():
            from tqdm import tqdm
            self.bar = tqdm(total=total, initial=initial, unit="frame", file=self.stream, dynamic_ncols=True)

    def update(self, sim, frames, wall, steps):
        s = sim.state
        rate = steps / wall if wall > 0 else 0.0
        info = f"t={s.time:.4g}s steps/s={rate:,.0f} particles={s.n} dt={sim.last_dt:.3g} ({sim.stepper.limit})"
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix_str(info, refresh=False)
        else:
            print(f"frame {s.frame}/{frames} {info}", file=self.stream, flush=True)

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None
