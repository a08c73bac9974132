"""F_A = -c v_n (1 - d/h) u within d < h, v_n = (v_A - v_B)·u."""


def constants(params):
    return {"damping": params["damping"], "range": params["range"]}


def reach(range):
    return range


def pair(d, ux, uy, uz, vn, damping, range):
    f = -damping * vn * (1.0 - d / range)
    return f * ux, f * uy, f * uz


def time_step(state, constants, tables):
    """Damping: 2 m / c_total, c_total ~ 15 c (about 38 neighbours at a mean weight 0.4)."""
    free = ~state.fixed
    if not free.any() or constants["damping"] <= 0:
        return {}
    return {"damping": 2.0 * float(state.mass[free].min()) / (15.0 * constants["damping"])}
