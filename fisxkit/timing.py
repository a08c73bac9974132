"""Where the run time goes: seconds per part of the step, and a LAMMPS-like table."""
from __future__ import annotations

import time


class Timings(dict):
    """Accumulated seconds by part name, in first-seen order."""

    def tick(self, key, t0) -> float:
        """Add the time since ``t0`` to ``key``; returns now, for the next part."""
        now = time.perf_counter()
        self[key] = self.get(key, 0.0) + now - t0
        return now


def table(timings: dict, steps: int, particles: int) -> str:
    """Per-part table: seconds, share of the total, milliseconds per step, particle-steps/s."""
    total = sum(timings.values())
    if total <= 0 or steps <= 0:
        return ""
    width = max(len(k) for k in timings)
    lines = [f"{'part':<{width}}  {'seconds':>9}  {'share':>6}  {'ms/step':>8}  {'M part-steps/s':>14}",
             "-" * (width + 45)]
    for key, sec in timings.items():
        rate = particles * steps / sec / 1e6 if sec > 0 else float("inf")
        lines.append(f"{key:<{width}}  {sec:>9.3f}  {sec / total:>6.1%}  {1e3 * sec / steps:>8.3f}  {rate:>14.2f}")
    lines.append(f"{'total':<{width}}  {total:>9.3f}  {1:>6.1%}  {1e3 * total / steps:>8.3f}  "
                 f"{particles * steps / total / 1e6:>14.2f}")
    return "\n".join(lines)
