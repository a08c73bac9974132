"""F_A = -c v_n (1 - d/h) u within d < h, v_n = (v_A - v_B)·u."""


def constants(params):
    return {"damping": params["damping"], "range": params["range"]}


def reach(range):
    return range


def pair(d, ux, uy, uz, vn, damping, range):
    f = -damping * vn * (1.0 - d / range)
    return f * ux, f * uy, f * uz
