"""Memory: what this machine has available, and what a scene will need, estimated from its
description before anything is allocated.

The estimate counts, per particle, every state field the declared dynamics bring (float64,
with the index fields) and the backend's own per-particle arrays
(:attr:`~fisxkit.spec.BackendSpec.bytes_per_particle`: sorted copies, buffers, cell list),
and per topology row its columns; particles come from each generator's ``estimate`` (an
upper bound computed from the parameters alone) and from each emitting controller's bound over
the scene's duration. Validation refuses a scene whose estimate exceeds the memory available
(or ``scene.max_memory``), saying how much it needs.
"""
from __future__ import annotations

import os
from pathlib import Path

INDEX_BYTES = 8 + 1 + 4 + 4  # id, fixed, material, node
TABLE_ROW_BYTES = 64  # a topology row: index columns and data, with the backend's copies


def available() -> int:
    """Bytes this process may still allocate: the kernel's MemAvailable, capped by a cgroup
    limit where one applies."""
    free = None
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                free = int(line.split()[1]) * 1024
                break
    except (OSError, ValueError, IndexError):
        pass
    if free is None:
        try:
            free = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (ValueError, OSError, AttributeError):
            return 1 << 62  # unknown: do not refuse
    for limit, used in (("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory.current"),
                        ("/sys/fs/cgroup/memory/memory.limit_in_bytes", "/sys/fs/cgroup/memory/memory.usage_in_bytes")):
        try:
            cap = Path(limit).read_text().strip()
            if cap != "max":
                free = min(free, int(cap) - int(Path(used).read_text().strip()))
        except (OSError, ValueError):
            continue
    return max(free, 0)


def particle_bytes(field_shapes) -> int:
    """State bytes of one particle with the core fields and the fields of ``field_shapes``
    (name -> shape)."""
    from .state import CORE_FIELDS
    shapes = {f.name: f.shape for f in CORE_FIELDS} | dict(field_shapes)
    return INDEX_BYTES + sum(8 * (s[0] if s else 1) for s in shapes.values())


def gib(n) -> str:
    return f"{n / (1 << 30):.3g} GiB" if n >= 1 << 28 else f"{n / (1 << 20):.3g} MiB"
