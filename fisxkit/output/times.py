"""Frame times as decimals: frame k of a scene ends at k x frame_time, which floating-point
multiplication misses (3 x 0.05 is 0.15000000000000002)."""
from __future__ import annotations

from decimal import Decimal


def frame_time(frame: int, frame_time: float) -> float:
    """The float nearest to ``frame`` x ``frame_time`` computed in decimal, ``frame_time`` read as
    its shortest repr (the decimal written in the scene, for one of at most 17 digits): 0.15 for
    frame 3 of 0.05. Its repr is that decimal product whenever the product has at most 15
    significant digits."""
    return float(Decimal(repr(float(frame_time))) * frame)
