"""Radial viscosity: F_A = -c_AB v_n (1 - gap/s)² u for gap < s.

gap = d - (r_A + r_B), s = (r_A + r_B)/2 (half the mean diameter), c_AB = (c_A + c_B)/2 and
v_n = (v_A - v_B)·u. The paper writes C_s (s - gap)² (d/dt d): ours is the same with
c = C_s s², so the strength is a damping coefficient at contact (gap = 0, weight 1).
The weight grows to 9 at full overlap; the force is antisymmetric, so momentum is conserved.
"""


def constants(params):
    return {}


def reach(radius_i, radius_j):
    return 1.5 * (radius_i + radius_j)


def pair(d, ux, uy, uz, vn, radius_i, radius_j, viscosity_i, viscosity_j):
    s = 0.5 * (radius_i + radius_j)
    w = 1.0 - (d - 2.0 * s) / s
    f = -0.5 * (viscosity_i + viscosity_j) * vn * w * w
    return f * ux, f * uy, f * uz


def time_step(state, constants, tables):
    """Viscous: m / c_total for the lightest free particle, c_total ~ 12 neighbours at weight 1
    times the largest viscosity (an explicit dashpot is stable below 2 m / c)."""
    free = ~state.fixed
    c = float(state.viscosity.max()) if state.n else 0.0
    if not free.any() or c <= 0:
        return {}
    return {"viscous": float(state.mass[free].min()) / (12.0 * c)}
