"""Generated pair phases: one neighbour traversal per phase, written as a function of one
scope, and the drivers that schedule scopes over threads.

``_scope_phase<P>(i0, i1, cb, nx, ny, nz, ...)`` runs serially over the outer rows
``[i0, i1)`` of sorted arrays (``s_position`` ...), whose cell ``scell[i]`` is a cell of a
local grid of ``nx * ny * nz`` cells starting at ``cb`` in ``cell_lo``/``cell_hi`` (the rows of
each cell). It adds each outer row's own share to ``own_<out>[i]`` and, in a half
traversal, the partner's share to ``buf_<out>[j]`` (through blocks of stack scratch, so that
the loop over the partners vectorises: fisxkit/backends/scratch.py) and the shadow vertices' to
``vbuf_<out>[vslot[row]]``. ``_list_phase<P>(i0, i1, nb_start, nb_end, nb_items, scell, ...)``
is the same body over neighbour lists (fisxkit/backends/verlet.py) instead of the stencil,
and over each row's own list of faces and segments (``fl_*``, ``sl_*``: those within the
shadow reach plus the lists' skin, written by ``shadow_list_<kind>`` at every rebuild) instead
of its cell's binning. Neither owns a parallel loop: the drivers do.

* ``phase<P>`` (``single-scope``): ``_list_phase<P>`` over chunks of the sorted rows, each at
  least the lists' span long, in two colours (even chunks in parallel, then odd), writing the
  sorted sums ``so_<out>`` directly; shadow reactions into a buffer per chunk over the
  vertices only; then the buffers and the sorted sums into the state's rows.
* ``tiles_phase<P>`` (``multi-scope``): one call per tile, tiles in parallel; every tile's
  rows (owned first, then its halo) are its own copies, so tiles write disjoint rows; the
  backend then adds every copy's accumulator to its particle, in a fixed order.

``_scope_pairs<P>`` does the same for cylinder-cylinder contacts: the segments ``[A0, A1)``,
every pair once, in the cell (global coordinates) of the larger of their lower corners,
counted only inside the scope's block of cells.
"""
from __future__ import annotations

from .emit import (DV, components, emit_pair_geometry, emit_separation, emit_terms, emit_unit_vector,
                   field_reads, geometry_needed, side_vars, speculative, unpack_params)

HALF_STENCIL = [(0, 0, 0), (1, 0, 0), (-1, 1, 0), (0, 1, 0), (1, 1, 0)] + [
    (x, y, 1) for y in (-1, 0, 1) for x in (-1, 0, 1)]
FULL_STENCIL = [(x, y, z) for z in (-1, 0, 1) for y in (-1, 0, 1) for x in (-1, 0, 1)]
TILE_ARGS = ("ntiles", "tile_row", "tile_owned", "tile_cell", "tile_dims", "tile_org", "tile_block", "tile_seg")

# the all-scalar shadow geometry each kind's contacts call (as the generated module names it)
SCALAR_GEOMETRY = {"faces": ("_tri", "_feature", "_normal"), "cylinders": ("_seg",), "cylinder_pairs": ("_segseg",)}


def pair_sources(w, plan):
    w(0, f"_HALF = np.array({HALF_STENCIL!r}, dtype=np.int64)")
    w(0, f"_FULL = np.array({FULL_STENCIL!r}, dtype=np.int64)")
    w(0)
    kinds = {k for ks in plan.shadows.values() for k in ks}
    for kind in ("faces", "cylinders"):
        if kind in kinds:
            _shadow_list_source(w, kind)
    for phase in plan.phases:
        _phase_source(w, plan, phase)


class _Phase:
    """The names a phase's generated functions take."""

    def __init__(self, plan, phase):
        terms = plan.phases[phase]
        self.terms = terms
        self.outputs = plan.outputs(terms)
        self.half = plan.half(phase)
        self.reads = field_reads(plan, terms)
        self.need = geometry_needed(terms)
        gathered = ["position", "id"] + (["velocity"] if self.need & DV or "velocity" in self.reads else []) + \
            [f for f in self.reads if f not in ("position", "id", "velocity")]
        if plan.shadows:  # vertex particles meet other nodes' particles only through shadows
            gathered += [f for f in ("node", "geom_node") if f not in gathered]
        self.gathered = gathered
        self.sorted = [f"s_{f}" for f in gathered]
        self.kinds = plan.shadows.get(phase, {})
        self.sterms = [t for t in terms if t.bound.spec.shadows]
        self.pterms = [t for t in terms if t.bound.spec.between_particles]  # wall laws act through shadows only
        self.params = list(dict.fromkeys([f"P{t.index}" for t in terms] + [f"P{i}" for i in self.kinds.values()]))
        shadow = ["rank", "sh2"] if self.kinds else []  # sh2: squared reach of the shadow dynamics
        if "faces" in self.kinds:
            shadow += ["tri", "tri_node", "fc_start", "fc_items", "fc_lo", "fc_hi", "fv_start", "fv_items"]
        if "cylinders" in self.kinds or "cylinder_pairs" in self.kinds:
            shadow += ["seg", "seg_node", "sc_start", "sc_items", "sc_ranges", "sc_lo", "sc_hi", "sv_start", "sv_items"]
        self.shadow = shadow
        # single-scope: each sorted row's faces and segments within the shadow reach and the lists' skin
        self.slists = (["fl_start", "fl_end", "fl_items", "fe_shared"] if "faces" in self.kinds else []) + \
            (["sl_start", "sl_end", "sl_items"] if "cylinders" in self.kinds else [])
        self.own = [f"own_{o.name}" for o in self.outputs]
        self.buf = [f"buf_{o.name}" for o in self.outputs] if self.half else []
        # shadow reactions go to the vertices' slots (``vslot[row]``) of ``vbuf_<out>``
        self.vslot = ["vslot"] if self.kinds else []
        self.vbuf = [f"vbuf_{o.name}" for o in self.outputs] if self.kinds else []
        self.data = ["rc2"] + self.sorted + self.params + self.shadow  # what every scope call passes on


def _earlier(plan, phase):
    """What the phases before ``phase`` copy into sorted order, and the outputs they write."""
    copied, written = set(), set()
    for p in plan.phases:
        if p == phase:
            break
        copied.update(_Phase(plan, p).gathered)
        written.update(o.name for o in plan.outputs(plan.phases[p]))
    return copied, written


def unzeroed_outputs(plan) -> set:
    """The accumulators a pair phase sets that no phase reads before: the backend need not zero
    them (one read at or before its first writing phase must see 0, as if zeroed)."""
    read, written, unzeroed = set(), set(), set()
    for phase, terms in plan.phases.items():
        read.update(_Phase(plan, phase).gathered)
        for o in plan.outputs(terms):
            if o.name not in written and o.name not in read:
                unzeroed.add(o.name)
            written.add(o.name)
    return unzeroed


def _fresh(plan, phase, gathered):
    """What a phase copies into sorted order: what it reads less what an earlier phase of the step
    copied already and no earlier phase writes (the copies are shared; between phases only the
    phases' sums reach the state)."""
    copied, written = _earlier(plan, phase)
    return [f for f in gathered if f not in copied or f in written]


def _phase_source(w, plan, phase):
    ph = _Phase(plan, phase)
    fresh = _fresh(plan, phase, ph.gathered)
    w(0, f"GATHER_phase{phase} = {tuple(fresh)!r}")
    w(0, f"HALF_phase{phase} = {ph.half!r}")
    w(0)
    first = phase == next(iter(plan.phases))
    if first:  # the first copies also measure the largest move since ``ref`` (the lists' skin check)
        w(0, "@njit(parallel=True, cache=True, fastmath=True, error_model='numpy')")
        w(0, f"def gather_phase{phase}({', '.join(['order', 'ref', *fresh, *(f's_{f}' for f in fresh)])}):")
        w(1, "m = 0.0")
    else:
        w(0, f"@njit({'parallel=True, ' if fresh else ''}cache=True, fastmath=True, error_model='numpy')")
        w(0, f"def gather_phase{phase}({', '.join(['order', *fresh, *(f's_{f}' for f in fresh)])}):")
    if not fresh:  # an earlier phase copied all it reads
        w(1, "return")
    else:
        w(1, "for s in prange(order.shape[0]):")
        w(2, "o = order[s]")
    for f in fresh:
        if plan.fields[f] == ():
            w(2, f"s_{f}[s] = {f}[o]")
        else:
            for k in range(plan.fields[f][0]):
                w(2, f"s_{f}[s, {k}] = {f}[o, {k}]")
    if first:
        w(2, "m = max(m, (position[o, 0] - ref[o, 0]) ** 2 + (position[o, 1] - ref[o, 1]) ** 2 + "
             "(position[o, 2] - ref[o, 2]) ** 2)")
        w(1, "return m")
    w(0)
    w(0)
    _scope_source(w, plan, phase, ph, listed=False)
    _scope_source(w, plan, phase, ph, listed=True)
    pairs = "cylinder_pairs" in ph.kinds
    if pairs:
        _pairs_source(w, plan, phase, ph)
    data = ", ".join(ph.data)
    _list_driver(w, plan, phase, ph, data, pairs)

    # multi-scope: one scope per tile, tiles in parallel, each writing only its own rows
    sig = list(TILE_ARGS) + ["ident", "scell", "cell_lo", "cell_hi"] + ph.data + ph.own
    w(0, f"ARGS_tiles_phase{phase} = {tuple(sig)!r}")
    w(0)
    w(0, "@njit(parallel=True, cache=True, fastmath=True, error_model='numpy')")
    w(0, f"def tiles_phase{phase}({', '.join(sig)}):")
    w(1, "for t in prange(ntiles):")
    w(2, "r0 = tile_row[t]")
    own = ", ".join(ph.own)
    vert = f", ident, {own}" if ph.kinds else ""  # a tile's vertex rows are its own copies
    w(2, f"_scope_phase{phase}(r0, r0 + tile_owned[t], tile_cell[t], tile_dims[t, 0], tile_dims[t, 1], tile_dims[t, 2], "
         f"scell, cell_lo, cell_hi, {data}, {own}{', ' + own if ph.half else ''}{vert})")
    if pairs:
        w(2, f"_scope_pairs{phase}(tile_seg[t, 0], tile_seg[t, 1], tile_cell[t], tile_org[t, 0], tile_org[t, 1], "
             f"tile_org[t, 2], tile_dims[t, 0], tile_dims[t, 1], tile_dims[t, 2], tile_block[t, 0], tile_block[t, 1], "
             f"tile_block[t, 2], tile_block[t, 3], tile_block[t, 4], tile_block[t, 5], {data}, ident, {own})")
    w(0)
    w(0)


def _scope_source(w, plan, phase, ph, listed):
    """The traversal of one scope's outer rows [i0, i1): over the cells of the stencil, or
    (``listed``) over each row's neighbour list ``nb_items[nb_start[i]:nb_end[i]]``."""
    where = ["nb_start", "nb_end", "nb_items", "scell"] + ph.slists if listed else \
        ["cb", "nx", "ny", "nz", "scell", "cell_lo", "cell_hi"]
    sig = ["i0", "i1"] + where + ph.data + ph.own + ph.buf + ph.vslot + ph.vbuf
    w(0, "@njit(cache=True, fastmath=True, error_model='numpy')")
    w(0, f"def _{'list' if listed else 'scope'}_phase{phase}({', '.join(sig)}):")
    if listed:
        w(1, "cb = 0")
    else:
        w(1, "nxy = nx * ny")
    i_lines, i_vars = side_vars(plan, ph.reads, "i", "_i")
    j_lines, j_vars = side_vars(plan, ph.reads, "j", "_j")
    side = {**i_vars, **j_vars}
    unpack_params(w, 1, plan, ph.terms)
    for kind, index in ph.kinds.items():
        w(1, f"self_{kind} = P{index}[0] > 0.0")
    stencil = "_HALF" if ph.half else "_FULL"
    if listed and "faces" in ph.kinds:  # room for the longest list of faces of these rows
        w(1, "m = 1")
        w(1, "for i in range(i0, i1):")
        w(2, "m = max(m, fl_end[i] - fl_start[i])")
        w(1, "fpt = np.empty((m, 6))")
        w(1, "ffeat = np.empty(m, np.int64)")
        w(1, "fkey = np.empty(m, np.int64)")
    staged = ph.half  # the partners' shares go through stack blocks (fisxkit/backends/scratch.py)
    # a cell traversal reaches about six times the pairs within the cutoff: where the pair body
    # reads more than the positions, the rows within it are picked out first (measured: a force
    # phase twice as fast, a density phase, which reads the positions only, a fifth slower)
    compact = staged and not listed and bool(set(ph.gathered) - {"position", "id", "node", "geom_node"})
    stage = [f"t_{o.name}{comp}" for o in ph.outputs for comp in components(o.shape)] if staged else []
    for name in stage:
        w(1, f"{name} = carray(_stack_block(), _BLOCK)")
    if compact:
        w(1, "rows_ = carray(_stack_rows(), _BLOCK)")
    w(1, "for i in range(i0, i1):")
    d = 2
    w(d, "xi = s_position[i, 0]")
    w(d, "yi = s_position[i, 1]")
    w(d, "zi = s_position[i, 2]")
    w(d, "id_i_ = s_id[i]")
    geometry = bool(plan.shadows)
    if geometry:
        w(d, "node_i_ = s_node[i]")
        w(d, "geom_i_ = s_geom_node[i] >= 0")
    if "velocity" in ph.gathered:
        w(d, "vix = s_velocity[i, 0]")
        w(d, "viy = s_velocity[i, 1]")
        w(d, "viz = s_velocity[i, 2]")
    for line in i_lines:
        w(d, line)
    for o in ph.outputs:
        for comp in components(o.shape):
            w(d, f"a_{o.name}{comp} = 0.0")
    w(d, "c = scell[i]")
    if listed:  # the row's partners: list slots [lo, hi), or the rows [lo, hi) of each stencil cell
        lo, hi, at, depth = "nb_start[i]", "nb_end[i]", "nb_items[{}]", d
    else:
        w(d, "cz = c // nxy")
        w(d, "cy = (c - cz * nxy) // nx")
        w(d, "cx = c - cz * nxy - cy * nx")
        w(d, f"for t in range({stencil}.shape[0]):")
        w(d + 1, f"qx = cx + {stencil}[t, 0]")
        w(d + 1, f"qy = cy + {stencil}[t, 1]")
        w(d + 1, f"qz = cz + {stencil}[t, 2]")
        w(d + 1, "if qx < 0 or qx >= nx or qy < 0 or qy >= ny or qz < 0 or qz >= nz:")
        w(d + 2, "continue")
        w(d + 1, "q = cb + qx + nx * (qy + ny * qz)")
        w(d + 1, "j0 = cell_lo[q]")
        if ph.half:
            w(d + 1, "if t == 0:")
            w(d + 2, "j0 = i + 1")
        lo, hi, at, depth = "j0", "cell_hi[q]", "{}", d + 1
    if compact:  # a cell's rows within the cutoff first
        at = "rows_[{}]"
        w(depth, f"for b_ in range({lo}, {hi}, _BLOCK):")
        w(depth + 1, "m_ = 0")
        w(depth + 1, f"for j in range(b_, min(b_ + _BLOCK, {hi})):")
        w(depth + 2, "ex = xi - s_position[j, 0]")
        w(depth + 2, "ey = yi - s_position[j, 1]")
        w(depth + 2, "ez = zi - s_position[j, 2]")
        w(depth + 2, "rows_[m_] = j")
        w(depth + 2, "m_ += 1 if ex * ex + ey * ey + ez * ez < rc2 else 0")
        w(depth + 1, "for q_ in range(m_):")
        w(depth + 2, "j = rows_[q_]")
        dd = depth + 2
    elif staged:  # a block of partners computed into the stack (this loop vectorises), then scattered
        at = at.format("b_ + {}")
        w(depth, f"for b_ in range({lo}, {hi}, _BLOCK):")
        w(depth + 1, f"m_ = min(_BLOCK, {hi} - b_)")
        w(depth + 1, "for q_ in range(m_):")
        w(depth + 2, f"j = {at.format('q_')}")
        dd = depth + 2
    else:
        w(depth, f"for e_ in range({lo}, {hi}):")
        w(depth + 1, f"j = {at.format('e_')}")
        dd = depth + 1
    if not ph.half and not listed:  # a full list never names the row itself
        w(dd, "if j == i:")
        w(dd + 1, "continue")
    # no branch on the cutoff (a list holds a third more pairs than the cutoff: the CPU would
    # mispredict it): pairs beyond it, or of a geometry vertex and another node (they meet
    # through the shadow instead), are masked out of every term
    w(dd, "dx = xi - s_position[j, 0]")
    w(dd, "dy = yi - s_position[j, 1]")
    w(dd, "dz = zi - s_position[j, 2]")
    w(dd, "d2 = dx * dx + dy * dy + dz * dz")
    if geometry:
        w(dd, "in_ = (d2 < rc2) & ((node_i_ == s_node[j]) | ((geom_i_ | (s_geom_node[j] >= 0)) == False))")
    else:
        w(dd, "in_ = d2 < rc2")
    if not all(speculative(t) for t in ph.pterms):
        w(dd, "if not in_:")
        for name in stage:
            w(dd + 1, f"{name}[q_] = 0.0")
        w(dd + 1, "continue")
    w(dd, "id_j_ = s_id[j]")  # loaded whether or not the pair is coincident: a conditional load would not vectorise
    emit_pair_geometry(w, dd, ph.need, "j", "id_i_ < id_j_", selects=True)
    for line in j_lines:
        w(dd, line)
    emit_terms(w, dd, ph.pterms, ph.outputs, side, guard=True, mask="in_")
    for o in ph.outputs:
        for comp in components(o.shape):
            w(dd, f"a_{o.name}{comp} += p_{o.name}{comp}")
            if staged:
                w(dd, f"t_{o.name}{comp}[q_] = p_{o.name}{comp}")
    if staged:
        w(depth + 1, "for q_ in range(m_):")
        w(depth + 2, f"j = {at.format('q_')}")
        for o in ph.outputs:
            sign = "-=" if o.reaction == "opposite" else "+="
            for comp in components(o.shape):
                w(depth + 2, f"buf_{o.name}[j{', ' + comp[1:] if comp else ''}] {sign} t_{o.name}{comp}[q_]")
    if "faces" in ph.kinds:
        _emit_shadow(w, d, plan, ph, "faces", listed)
    if "cylinders" in ph.kinds:
        _emit_shadow(w, d, plan, ph, "cylinders", listed)
    for o in ph.outputs:
        for comp in components(o.shape):
            w(d, f"own_{o.name}[i{', ' + comp[1:] if comp else ''}] += a_{o.name}{comp}")
    w(0)
    w(0)


def _interpolated(plan, fields, suffix, ranks, weights):
    """Lines setting ``<field><suffix>`` on a shadow: the vertex values weighted, except the
    inverse mass, sum w² / m (the effective inverse mass of a point of the simplex)."""
    lines = []
    for f in fields:
        def mix(sub=""):
            return " + ".join(f"{wt}{' * ' + wt if f == 'inv_mass' else ''} * s_{f}[{r}{sub}]"
                              for r, wt in zip(ranks, weights))
        shape = plan.fields[f]
        if shape == ():
            lines.append(f"{f}{suffix} = {mix()}")
        else:
            lines.append(f"{f}{suffix} = ({', '.join(mix(f', {k}') for k in range(shape[0]))})")
    return lines


def _emit_contact(w, d, plan, ph, i_ranks, i_weights, j_ranks, j_weights, fallback):
    """Geometry, fields, terms and scatter for one shadow contact; dx, dy, dz, d2 are set."""
    reads = field_reads(plan, ph.sterms)
    emit_unit_vector(w, d, "1e-12", fallback)  # on the surface itself (round-off aside): the normal
    if ph.need & DV:
        for k, c in enumerate("xyz"):
            vi = f"vi{c}" if i_ranks is None else " + ".join(f"{wt} * s_velocity[{r}, {k}]" for r, wt in zip(i_ranks, i_weights))
            vj = " + ".join(f"{wt} * s_velocity[{r}, {k}]" for r, wt in zip(j_ranks, j_weights))
            w(d, f"dv{c} = ({vi}) - ({vj})")
        w(d, "vn = dvx * ux + dvy * uy + dvz * uz")
    if i_ranks is not None:
        for line in _interpolated(plan, reads, "_i", i_ranks, i_weights):
            w(d, line)
    for line in _interpolated(plan, reads, "_j", j_ranks, j_weights):
        w(d, line)
    side = {f"{f}{s}": f"{f}{s}" for f in reads for s in ("_i", "_j")}
    # a wall law (between_particles=False) is a particle's against geometry: not between two cylinders
    terms = ph.sterms if i_ranks is None else [t for t in ph.sterms if t.bound.spec.between_particles]
    emit_terms(w, d, terms, ph.outputs, side, guard=True)
    for o in ph.outputs:
        for comp in components(o.shape):
            sub = f", {comp[1:]}" if comp else ""
            same = "+=" if o.reaction == "equal" else "-="
            if i_ranks is None:
                w(d, f"a_{o.name}{comp} += p_{o.name}{comp}")
            else:
                for r, wt in zip(i_ranks, i_weights):
                    w(d, f"vbuf_{o.name}[vslot[{r}]{sub}] += {wt} * p_{o.name}{comp}")
            for r, wt in zip(j_ranks, j_weights):
                w(d, f"vbuf_{o.name}[vslot[{r}]{sub}] {same} {wt} * p_{o.name}{comp}")


def _shadow_list_source(w, kind):
    """``shadow_list_<kind>``: for each sorted row, the faces (segments) binned in its cell,
    not its own (neither one it is a vertex of nor, unless ``own``, one of its node), whose
    closest point lies within ``sqrt(cut2)``, in binned order (so a phase
    meets its contacts in the order the cell gives). ``blo``, ``bhi``: the binned items' boxes
    (in binned order, grown to hold every such point). The ``count`` pass writes the boxes
    holding each row into ``start[i + 1]`` (room, after the caller's cumulative sum); the
    other writes the items from ``start[i]`` to ``end[i]``."""
    faces = kind == "faces"
    pre, verts = ("fc", "tri") if faces else ("sc", "seg")
    ranks = ["ra", "rb", "rc_"] if faces else ["ra", "rb"]
    inside = ("(xi >= blo[e, 0]) & (xi <= bhi[e, 0]) & (yi >= blo[e, 1]) & (yi <= bhi[e, 1]) & "
              "(zi >= blo[e, 2]) & (zi <= bhi[e, 2])")
    w(0, "@njit(parallel=True, cache=True, fastmath=True, error_model='numpy')")
    w(0, f"def shadow_list_{kind}(spos, snode, scell, {pre}_start, {pre}_items, blo, bhi, {verts}, {verts}_node, own, rank, cut2, "
         "count, start, end, items):")
    w(1, "for i in prange(spos.shape[0]):")
    w(2, "xi, yi, zi = spos[i, 0], spos[i, 1], spos[i, 2]")
    w(2, "c = scell[i]")
    w(2, "if count:")
    w(3, "k = 0")
    w(3, f"for e in range({pre}_start[c], {pre}_start[c + 1]):")
    w(4, f"k += {inside}")
    w(3, "start[i + 1] = k")
    w(3, "continue")
    w(2, "p = start[i]")
    w(2, f"for e in range({pre}_start[c], {pre}_start[c + 1]):")
    w(3, f"if not ({inside}):")
    w(4, "continue")
    w(3, f"f = {pre}_items[e]")
    for k, r in enumerate(ranks):
        w(3, f"{r} = rank[{verts}[f, {k}]]")
    w(3, f"if {' or '.join(f'{r} == i' for r in ranks)} or (not own and {verts}_node[f] == snode[i]):")
    w(4, "continue")
    coords = ", ".join(f"spos[{r}, {k}]" for r in ranks for k in range(3))
    w(3, f"px, py, pz, {'wa, wb, wc' if faces else 'tt'}, region = {'_tri' if faces else '_seg'}(xi, yi, zi, {coords})")
    w(3, "if (xi - px) ** 2 + (yi - py) ** 2 + (zi - pz) ** 2 < cut2:")
    w(4, "items[p] = f")
    w(4, "p += 1")
    w(2, "end[i] = p")
    w(0)
    w(0)


def _emit_shadow(w, d, plan, ph, kind, listed):
    """Inside particle i's loop: contacts with the faces (or cylinders) listed in its cell or
    (``listed``) in its own list (``fl_items[fl_start[i]:fl_end[i]]``, by distance: no
    own face, no box test). Vertices are rows of the sorted arrays through ``rank`` (the
    identity for a tile, whose tables already name its rows)."""
    faces = kind == "faces"
    start, items, verts = ("fc_start", "fc_items", "tri") if faces else ("sc_start", "sc_items", "seg")
    if listed and faces:
        _emit_listed_faces(w, d, plan, ph)
        return
    if listed:
        items = "sl_items"
        w(d, "for e in range(sl_start[i], sl_end[i]):")
    else:
        w(d, f"for e in range({start}[cb + c], {start}[cb + c + 1]):")
    d += 1
    w(d, f"f = {items}[e]")
    names = ["va", "vb", "vc"] if faces else ["va", "vb"]
    ranks = ["ra", "rb", "rc_"] if faces else ["ra", "rb"]
    for k, (r, v) in enumerate(zip(ranks, names)):
        w(d, f"{r} = rank[{verts}[f, {k}]]")
    if not listed:
        w(d, f"if {' or '.join(f'{r} == i' for r in ranks)}:")
        w(d + 1, "continue")
        pre = "fc" if faces else "sc"
        w(d, f"if (xi < {pre}_lo[f, 0] or xi > {pre}_hi[f, 0] or yi < {pre}_lo[f, 1] or yi > {pre}_hi[f, 1]"
             f" or zi < {pre}_lo[f, 2] or zi > {pre}_hi[f, 2]):")
        w(d + 1, "continue  # outside the grown box: too far")
    w(d, f"if not self_{kind} and {verts}_node[f] == node_i_:")
    w(d + 1, "continue")
    coords = ", ".join(f"s_position[{r}, {k}]" for r in ranks for k in range(3))
    if faces:
        w(d, f"px, py, pz, wa, wb, wc, region = _tri(xi, yi, zi, {coords})")
        weights = ["wa", "wb", "wc"]
    else:
        w(d, f"px, py, pz, tt, region = _seg(xi, yi, zi, {coords})")
        w(d, "wa = 1.0 - tt")
        weights = ["wa", "tt"]
    emit_separation(w, d, "px", "py", "pz", "sh2")
    if faces:
        w(d, "if not _face_counts(f, wa, wb, wc, xi, yi, zi, tri, fv_start, fv_items, s_position, rank):")
        fallback = f"_normal({coords})"
    else:
        w(d, "if not _seg_counts(f, tt, xi, yi, zi, seg, sv_start, sv_items, s_position, rank):")
        fallback = "(1.0, 0.0, 0.0)"
    w(d + 1, "continue")
    _emit_contact(w, d, plan, ph, None, None, ranks, weights, fallback)


def _emit_listed_faces(w, d, plan, ph):
    """Inside particle i's loop: contacts with its listed faces, in two passes. The first finds
    every listed face's closest point (``fpt``), its feature (``ffeat``; -1 for a face of the
    particle's own mesh when self-contact is off) and, on an edge or vertex, which one of the
    mesh (``fkey``); the second applies the contacts. Every face sharing an edge or vertex
    within the reach is listed, unless the particle is a vertex of it: for a particle that is
    no geometry vertex, ownership counts the listed faces that found the same edge or vertex
    against those that share it (``fe_shared``, the faces at a vertex); for a geometry vertex
    it reads the sharing faces' features (``face_counts_known``)."""
    ranks = ["ra", "rb", "rc_"]
    coords = ", ".join(f"s_position[{r}, {k}]" for r in ranks for k in range(3))
    w(d, "k0 = fl_start[i]")
    w(d, "k1 = fl_end[i]")
    w(d, "for e in range(k0, k1):")
    w(d + 1, "f = fl_items[e]")
    w(d + 1, "if not self_faces and tri_node[f] == node_i_:")
    w(d + 2, "ffeat[e - k0] = -1")
    w(d + 2, "fkey[e - k0] = -1 - e")
    w(d + 2, "continue")
    for k, r in enumerate(ranks):
        w(d + 1, f"{r} = rank[tri[f, {k}]]")
    w(d + 1, f"px, py, pz, wa, wb, wc, region = _tri(xi, yi, zi, {coords})")
    for k, v in enumerate(("px", "py", "pz", "wa", "wb", "wc")):
        w(d + 1, f"fpt[e - k0, {k}] = {v}")
    w(d + 1, "r_ = _feature(wa, wb, wc)")
    w(d + 1, "ffeat[e - k0] = r_")
    w(d + 1, "fkey[e - k0] = _feature_key(r_, tri[f, 0], tri[f, 1], tri[f, 2]) if r_ > 0 else -1 - e")
    w(d, "for e in range(k0, k1):")
    d += 1
    w(d, "if ffeat[e - k0] < 0:")
    w(d + 1, "continue")
    w(d, "f = fl_items[e]")
    for k, r in enumerate(ranks):
        w(d, f"{r} = rank[tri[f, {k}]]")
    for k, v in enumerate(("px", "py", "pz", "wa", "wb", "wc")):
        w(d, f"{v} = fpt[e - k0, {k}]")
    emit_separation(w, d, "px", "py", "pz", "sh2")
    w(d, "r_ = ffeat[e - k0]")
    w(d, "if r_ > 0 and geom_i_:  # a face the particle is a vertex of is not listed: the mesh decides")
    w(d + 1, "if not _face_counts_known(f, wa, wb, wc, xi, yi, zi, tri, fv_start, fv_items, s_position, rank, "
             "fl_items, k0, k1, ffeat):")
    w(d + 2, "continue")
    w(d, "elif r_ > 0:")
    w(d + 1, "u_ = tri[f, max(r_ - 4, 0)]")
    w(d + 1, "shared_ = fe_shared[f, r_ - 1] if r_ <= 3 else fv_start[u_ + 1] - fv_start[u_] - 1")
    w(d + 1, "if not _listed_face_counts(e - k0, k1 - k0, fkey, fl_items, k0, f, shared_):")
    w(d + 2, "continue")
    _emit_contact(w, d, plan, ph, None, None, ranks, ["wa", "wb", "wc"], f"_normal({coords})")


def _pairs_source(w, plan, phase, ph):
    """Cylinder-cylinder contacts of the segments [A0, A1): every pair whose grown boxes share
    a cell, once, in the cell of the larger of their lower corners (``sc_ranges``: global cell
    coordinates), when that cell lies in the scope's block [bx0, bx1) x [by0, by1) x [bz0, bz1);
    the scope's cell (x, y, z) is ``cb`` + the local index from its origin (ox, oy, oz)."""
    sig = (["A0", "A1", "cb", "ox", "oy", "oz", "nx", "ny", "nz", "bx0", "bx1", "by0", "by1", "bz0", "bz1"] + ph.data +
           ph.vslot + ph.vbuf)
    w(0, "@njit(cache=True, fastmath=True, error_model='numpy')")
    w(0, f"def _scope_pairs{phase}({', '.join(sig)}):")
    unpack_params(w, 1, plan, ph.terms)
    for kind, index in ph.kinds.items():
        w(1, f"self_{kind} = P{index}[0] > 0.0")
    w(1, "for A in range(A0, A1):")
    d = 2
    w(d, "a0 = seg[A, 0]")
    w(d, "a1 = seg[A, 1]")
    w(d, "ra0 = rank[a0]")
    w(d, "ra1 = rank[a1]")
    w(d, "for z in range(max(sc_ranges[A, 4], bz0), min(sc_ranges[A, 5] + 1, bz1)):")
    w(d + 1, "for y in range(max(sc_ranges[A, 2], by0), min(sc_ranges[A, 3] + 1, by1)):")
    w(d + 2, "for x in range(max(sc_ranges[A, 0], bx0), min(sc_ranges[A, 1] + 1, bx1)):")
    d += 3
    w(d, "cell = cb + (x - ox) + nx * ((y - oy) + ny * (z - oz))")
    w(d, "for e in range(sc_start[cell], sc_start[cell + 1]):")
    d += 1
    w(d, "B = sc_items[e]")
    w(d, "if B <= A:")
    w(d + 1, "continue")
    w(d, "b0 = seg[B, 0]")
    w(d, "b1 = seg[B, 1]")
    w(d, "if b0 == a0 or b0 == a1 or b1 == a0 or b1 == a1:")
    w(d + 1, "continue")
    w(d, "if not self_cylinder_pairs and seg_node[A] == seg_node[B]:")
    w(d + 1, "continue")
    w(d, "if (max(sc_ranges[A, 0], sc_ranges[B, 0]) != x or max(sc_ranges[A, 2], sc_ranges[B, 2]) != y"
         " or max(sc_ranges[A, 4], sc_ranges[B, 4]) != z):")
    w(d + 1, "continue  # this pair is handled in another cell")
    w(d, "rb0 = rank[b0]")
    w(d, "rb1 = rank[b1]")
    args = ", ".join(f"s_position[{r}, {k}]" for r in ("ra0", "ra1", "rb0", "rb1") for k in range(3))
    w(d, f"ss, tt = _segseg({args})")
    w(d, "ws = 1.0 - ss")
    w(d, "wt = 1.0 - tt")
    for k, c in enumerate("xyz"):
        w(d, f"d{c} = (ws * s_position[ra0, {k}] + ss * s_position[ra1, {k}]) - "
             f"(wt * s_position[rb0, {k}] + tt * s_position[rb1, {k}])")
    w(d, "d2 = dx * dx + dy * dy + dz * dz")
    w(d, "if d2 >= sh2:")
    w(d + 1, "continue")
    _emit_contact(w, d, plan, ph, ["ra0", "ra1"], ["ws", "ss"], ["rb0", "rb1"], ["wt", "tt"], "(1.0, 0.0, 0.0)")
    w(0)
    w(0)


def _list_driver(w, plan, phase, ph, data, pairs):
    """``phase<P>`` of ``single-scope``: the rows cut into chunks (``chunk``: their bounds). In a
    half traversal a chunk writes its own rows and rows less than the lists' span after them:
    ``coloured`` (every chunk at least a span long), the even chunks, then the odd ones, run in
    parallel and write disjoint rows of the sorted sums ``so_<out>`` directly; otherwise (too
    few span-long chunks to keep the threads busy) every chunk runs at once and writes its
    partners' shares into its own buffer ``chunk_buf_<out>[k]``, added after in chunk order.
    Shadow reactions go to a buffer per chunk over the vertices only. Then the vertex buffers
    are added in chunk order and the sorted sums go to the state's rows."""
    outs = [o.name for o in ph.outputs]
    written = _earlier(plan, phase)[1]
    so = [f"so_{o}" for o in outs]
    vert = ["vrows"] + [f"chunk_vbuf_{o}" for o in outs] if ph.kinds else []
    bufs = [f"chunk_buf_{o}" for o in outs] if ph.half else []
    sig = ["n", "nchunks", "chunk", "coloured", "order", "nb_start", "nb_end", "nb_items", "scell"] + ph.slists + \
        ["nx", "ny", "nz"] + ph.data + so + bufs + ph.vslot + vert + outs
    w(0, f"ARGS_phase{phase} = {tuple(sig)!r}")
    w(0)
    w(0, "@njit(parallel=True, cache=True, fastmath=True, error_model='numpy')")
    w(0, f"def phase{phase}({', '.join(sig)}):")
    targets = ", ".join(so)
    vtargets = ", vslot, " + ", ".join(f"chunk_vbuf_{o}[k]" for o in outs) if ph.kinds else ""
    lists = "".join(f"{a}, " for a in ph.slists)
    call = (f"_list_phase{phase}(chunk[k], chunk[k + 1], nb_start, nb_end, nb_items, scell, {lists}{data}, "
            f"{targets}{', ' + targets if ph.half else ''}{vtargets})")
    if ph.half:
        w(1, "passes = 2 if coloured else 1")
        w(1, "for colour in range(passes):")
        w(2, "for kk in prange((nchunks + passes - 1 - colour) // passes):")
        w(3, "k = passes * kk + colour")
        for t, b in zip(so, bufs):  # coloured: chunks write their partners' sums directly
            w(3, f"p_{t} = {t} if coloured else {b}[k]")
        w(3, call.replace(f"{targets}, {targets}", f"{targets}, " + ", ".join(f"p_{t}" for t in so)))
        w(1, "if not coloured:")
        for o in outs:
            w(2, f"_add_chunks(chunk_buf_{o}.reshape((nchunks, -1)), so_{o}.reshape(-1))")
    else:
        w(1, "for k in prange(nchunks):")
        w(2, call)
    if pairs:
        w(1, "m = seg.shape[0]")
        w(1, "for k in prange(nchunks):")
        w(2, f"_scope_pairs{phase}(k * m // nchunks, (k + 1) * m // nchunks, 0, 0, 0, 0, nx, ny, nz, 0, nx, 0, ny, 0, nz, "
             f"{data}{vtargets})")
    rows = "{0}.reshape(({0}.shape[0], -1))"
    for o in outs:
        if ph.kinds:
            w(1, f"_add_vertex_chunks(vrows, chunk_vbuf_{o}.reshape((nchunks, vrows.shape[0], -1)), {rows.format('so_' + o)})")
        # the first phase to write an output sets it (the backend does not zero it), a later one adds
        w(1, f"{'_scatter_sorted' if o in written else '_set_sorted'}(n, order, {rows.format('so_' + o)}, {rows.format(o)})")
    w(0)
    w(0)
