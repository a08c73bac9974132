"""Source emitters shared by the generated kernels (pair phases, bonds, bodies): a line
writer, parameter unpacking, pair geometry and the calls of the plugins' functions."""
from __future__ import annotations

GEOMETRY = ("d", "ux", "uy", "uz", "dx", "dy", "dz", "vn", "dvx", "dvy", "dvz")
DV = {"vn", "dvx", "dvy", "dvz"}  # geometry that needs the velocities


class Writer:
    def __init__(self):
        self.lines = []

    def __call__(self, depth, text=""):
        self.lines.append("    " * depth + text if text else "")

    def text(self):
        return "\n".join(self.lines) + "\n"


def unpack_params(w, depth, plan, terms):
    for t in {t.index: t for t in terms}.values():
        pos = 0
        for name, width in plan.params[t.index]:
            if width:
                w(depth, f"c{t.index}_{name} = ({', '.join(f'P{t.index}[{pos + k}]' for k in range(width))})")
            else:
                w(depth, f"c{t.index}_{name} = P{t.index}[{pos}]")
            pos += width or 1


def components(shape):
    return [""] if shape == () else [f"_{k}" for k in range(shape[0])]


def field_reads(plan, terms):
    """Fields read with _i/_j suffix by the terms of a pair phase (besides position)."""
    names = []
    for t in terms:
        for a in t.args + t.reach_args:
            if a[-2:] in ("_i", "_j") and a[:-2] in plan.fields and a[:-2] not in names:
                names.append(a[:-2])
    return names


def geometry_needed(terms):
    return {a for t in terms for a in t.args if a in GEOMETRY}


def arg_expr(t, a, side_vars):
    if a in GEOMETRY:
        return a
    if a in side_vars:
        return side_vars[a]
    return f"c{t.index}_{a}"


def emit_separation(w, depth, x, y, z, cutoff):
    """dx, dy, dz and d2 from particle i to the point (x, y, z); skip it at or beyond the cutoff."""
    w(depth, f"dx = xi - {x}")
    w(depth, f"dy = yi - {y}")
    w(depth, f"dz = zi - {z}")
    w(depth, "d2 = dx * dx + dy * dy + dz * dz")
    w(depth, f"if d2 >= {cutoff}:")
    w(depth + 1, "continue")


def emit_unit_vector(w, depth, below, fallback):
    """d and u from dx, dy, dz; ``fallback`` (an expression of three values) when d <= below."""
    w(depth, "d = np.sqrt(d2)")
    w(depth, f"if d > {below}:")
    w(depth + 1, "inv_d = 1.0 / d")
    w(depth + 1, "ux = dx * inv_d")
    w(depth + 1, "uy = dy * inv_d")
    w(depth + 1, "uz = dz * inv_d")
    w(depth, "else:")
    w(depth + 1, f"ux, uy, uz = {fallback}")


def emit_pair_geometry(w, depth, need, jidx, fallback_cmp, vel="s_velocity", selects=False):
    """d, the unit vector (coincident particles: a direction fixed by their ids, opposite for
    the two) and, if needed, the relative velocity; ``selects``: without branches."""
    if selects:
        w(depth, "d = np.sqrt(d2)")
        w(depth, "inv_d = 1.0 / d if d > 0.0 else 0.0")
        w(depth, f"ux = dx * inv_d if d > 0.0 else (1.0 if {fallback_cmp} else -1.0)")
        w(depth, "uy = dy * inv_d")
        w(depth, "uz = dz * inv_d")
    else:
        emit_unit_vector(w, depth, "0.0", f"(1.0 if {fallback_cmp} else -1.0), 0.0, 0.0")
    if need & DV:
        w(depth, f"dvx = vix - {vel}[{jidx}, 0]")
        w(depth, f"dvy = viy - {vel}[{jidx}, 1]")
        w(depth, f"dvz = viz - {vel}[{jidx}, 2]")
        w(depth, "vn = dvx * ux + dvy * uy + dvz * uz")


def speculative(t) -> bool:
    """Whether a term may be evaluated outside its reach and its result discarded: its
    functions are plain Python, jitted here with numpy's error model (no exception, only a
    value the select drops); a function the plugin jitted itself keeps its branch."""
    module = t.bound.module
    return not any(hasattr(getattr(module, name, None), "py_func") for name in (t.stage.function, t.stage.reach))


def emit_terms(w, depth, terms, outputs, side_vars, guard, mask=None):
    """Call every term; sum contributions per output into p_<out><comp>. ``guard``: each
    term only within its reach; with ``mask`` (a boolean expression: the pair counts), a
    speculative term is evaluated for every pair and selected by mask and reach, without a
    branch (a branch a CPU mispredicts costs more than the term)."""
    for o in outputs:
        for comp in components(o.shape):
            w(depth, f"p_{o.name}{comp} = 0.0")
    for t in terms:
        rargs = ", ".join(arg_expr(t, a, side_vars) for a in t.reach_args)
        if guard and mask is not None and speculative(t):
            w(depth, f"k{t.key}_ = {mask} & (d < _reach{t.key}({rargs}))")
            emit_call(w, depth, t, ", ".join(arg_expr(t, a, side_vars) for a in t.args), select=f"k{t.key}_")
            continue
        inner = depth
        if guard:
            w(depth, f"if {mask + ' and ' if mask else ''}d < _reach{t.key}({rargs}):")
            inner = depth + 1
        emit_call(w, inner, t, ", ".join(arg_expr(t, a, side_vars) for a in t.args))


def emit_call(w, depth, t, args, select=None):
    """``result = kernel(args)``, unpacked per output (one value or 3-tuple each; a tuple of
    them for several outputs), then added to the pair sums ``p_<output>`` (only where
    ``select`` holds, when given)."""
    targets = []
    for o in t.outputs:
        comps = [f"r{t.key}_{o.name}{c}" for c in components(o.shape)]
        targets.append(comps[0] if o.shape == () else "(" + ", ".join(comps) + ")")
    lhs = targets[0] if len(targets) == 1 else "(" + ", ".join(targets) + ")"
    if len(targets) == 1 and t.outputs[0].shape != ():
        lhs = lhs[1:-1]
    w(depth, f"{lhs} = _f{t.key}({args})")
    for o in t.outputs:
        for c in components(o.shape):
            value = f"r{t.key}_{o.name}{c}"
            w(depth, f"p_{o.name}{c} += {value if select is None else f'{value} if {select} else 0.0'}")


def side_vars(plan, names, idx, suffix, arr="s_"):
    """Local variable assignments for particle fields of one side of a pair."""
    lines, mapping = [], {}
    for f in names:
        shape = plan.fields[f]
        var = f"{f}{suffix}"
        if shape == ():
            lines.append(f"{var} = {arr}{f}[{idx}]")
        else:
            lines.append(f"{var} = ({', '.join(f'{arr}{f}[{idx}, {k}]' for k in range(shape[0]))})")
        mapping[var] = var
    return lines, mapping
