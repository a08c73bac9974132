"""single-scope's Verlet lists: exact lists, rebuilt exactly when needed, the same forces as a
fresh list every step, chunks that never share rows, float32 storage within its error, the
serial path for small scenes."""
import inspect
import platform
import re

import numba
import numpy as np
import pytest

from fisxkit.backends import single_scope
from fisxkit.backends.cells import CellList
from fisxkit.backends.verlet import NeighbourList, Verlet
from fisxkit.bench import box_yaml
from fisxkit.errors import SceneError
from fisxkit.simulation import from_text
from fisxkit_plugins.kernels.shadows import closest_on_segment, closest_on_triangle


def pairs_within(pos, cut):
    d = np.linalg.norm(pos[:, None, :] - pos[None, :, :], axis=2)
    i, j = np.nonzero((d < cut) & ~np.eye(len(pos), dtype=bool))
    return set(zip(i.tolist(), j.tolist()))


@pytest.mark.parametrize("per_row", [40.0, 0.5])  # 0.5: every slab overflows, the second pass is exact
def test_lists_hold_exactly_the_pairs_within_the_cutoff(per_row):
    rng = np.random.default_rng(3)
    pos = np.concatenate([rng.uniform(0, 4, (500, 3)), rng.normal(1.0, 0.1, (200, 3))])  # a dense clump too
    cells = CellList()
    cells.build(pos, 0.7)
    spos = pos[cells.order]
    want = pairs_within(spos, 0.7)
    for half in (True, False):
        nl = NeighbourList(half)
        nl.per_row = per_row
        nl.build(cells, spos, 0.7)
        got = [(i, int(j)) for i in range(len(pos)) for j in nl.items[nl.start[i]:nl.end[i]]]
        assert len(got) == len(set(got))  # no pair twice
        assert set(got) == ({(i, j) for i, j in want if j > i} if half else want)
        if half:
            assert nl.span == max(j - i for i, j in got)


def test_lists_leave_out_geometry_vertices_and_other_nodes_particles():
    """With faces or cylinders, a geometry vertex meets another node's particles only through
    its shadows: the lists hold every other pair within the cutoff, and not those."""
    rng = np.random.default_rng(5)
    pos = rng.uniform(0, 3, (600, 3))
    node = rng.integers(0, 3, 600).astype(np.int32)
    geom = np.where(rng.random(600) < 0.4, node, -1).astype(np.int64)  # some of each node are vertices
    cells = CellList()
    cells.build(pos, 0.7)
    o = cells.order
    spos, snode, sgeom = pos[o], node[o], geom[o]
    allowed = {(i, j) for i, j in pairs_within(spos, 0.7) if snode[i] == snode[j] or (sgeom[i] < 0 and sgeom[j] < 0)}
    assert len(allowed) < len(pairs_within(spos, 0.7))
    for half in (True, False):
        nl = NeighbourList(half)
        nl.build(cells, spos, 0.7, (snode, sgeom))
        got = {(i, int(j)) for i in range(len(pos)) for j in nl.items[nl.start[i]:nl.end[i]]}
        assert got == ({(i, j) for i, j in allowed if j > i} if half else allowed)


def test_a_list_is_stale_once_a_particle_has_moved_half_the_skin():
    v = Verlet(skin=0.1)
    pos = np.zeros((4, 3))
    assert v.stale(pos, 1.0, key=0)  # never built
    v.built(pos, 1.0, key=0)
    margin = v.cutoff - 1.0
    moved = pos.copy()
    moved[2, 0] = 0.49 * margin
    assert not v.stale(moved, 1.0, key=0)
    moved[2, 0] = 0.51 * margin
    assert v.stale(moved, 1.0, key=0) and v.dangerous == 0
    moved[2, 0] = 0.2 * margin
    assert v.stale(moved, 1.0 + 0.61 * margin, key=0)  # the reach grew into the skin
    assert not v.stale(moved, 1.0 + 0.59 * margin, key=0)
    assert v.stale(pos, 1.0, key=1)  # the rows changed
    moved[2, 0] = 1.01 * margin
    assert v.stale(moved, 1.0, key=0) and v.dangerous == 1
    # the faces' lists: the shadow reach at build plus the same margin
    v.built(pos, 1.0, key=0, shadow=0.5)
    assert v.shadow_cutoff == pytest.approx(0.5 + margin)
    moved[2, 0] = 0.2 * margin
    assert not v.stale(moved, 1.0, key=0, shadow=0.5 + 0.59 * margin)
    assert v.stale(moved, 1.0, key=0, shadow=0.5 + 0.61 * margin)  # the shadow reach grew into the skin
    assert v.stale(moved, 1.0 - 0.5 * margin, key=0, shadow=0.5 + 0.61 * margin)  # whatever the particles' reach


def box(n, **backend):
    extra = "".join(f", {k}: {v}" for k, v in backend.items())
    return from_text(box_yaml(n, threads=backend.pop("threads", 0)).replace(
        "backend: {type: single-scope, threads: 0}", f"backend: {{type: single-scope{extra}}}"), "<box>")


def test_reused_lists_give_the_forces_of_a_fresh_list_every_step():
    reused, fresh = box(12), box(12, skin=1e-7)
    for _ in range(40):
        reused.step()
        fresh.step()
    a, b = reused.backend.describe()["neighbour_lists"], fresh.backend.describe()["neighbour_lists"]
    assert a["rebuilds"] <= 3 and b["rebuilds"] == 40 and a["steps"] == b["steps"] == 40
    assert np.abs(reused.positions - fresh.positions).max() < 1e-12
    assert np.abs(reused.velocities - fresh.velocities).max() < 1e-10


def test_the_first_copies_measure_the_move_the_lists_are_checked_by(monkeypatch):
    """The first phase's sorted copies return the largest squared move since the build, which
    the list check reads instead of a pass of its own: the same move as that pass, and a run
    checked by it rebuilds at the same steps, to the bit, as one checked by the pass."""
    sim = box(12, skin=0.02)
    for _ in range(30):
        sim.step()
    b, s = sim.backend, sim.state
    measured = b._gather(next(iter(b.plan.phases)), s)
    assert measured > 0.0
    assert measured == pytest.approx(float(np.max(np.sum((s.position - b.verlet.ref) ** 2, axis=1))), rel=1e-12)

    def run(fused):
        if not fused:  # the copies are made, but the check measures the move itself
            gather = single_scope.SingleScope._gather
            monkeypatch.setattr(single_scope.SingleScope, "_gather", lambda self, phase, state: (gather(self, phase, state), None)[1])
        sim = box(12, skin=0.02)
        for _ in range(60):
            sim.step()
        monkeypatch.undo()
        return sim.backend.describe()["neighbour_lists"]["rebuilds"], sim.positions, sim.velocities
    (r1, x1, v1), (r2, x2, v2) = run(True), run(False)
    assert r1 == r2 >= 4 and np.array_equal(x1, x2) and np.array_equal(v1, v2)


@pytest.mark.parametrize("n, coloured", [(30, True), (16, False)])  # 16: too few span-long chunks: buffers
def test_chunks_never_share_rows_and_threads_do_not_change_the_run(monkeypatch, n, coloured):
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one core")
    monkeypatch.setattr(single_scope, "SERIAL_BELOW", 0)
    runs = []
    for threads in (1, 2):
        sim = box(n, threads=threads)
        for _ in range(20):
            sim.step()
        b = sim.backend
        assert b.coloured == coloured and b.describe()["neighbour_lists"]["coloured"] == coloured
        if coloured:  # a chunk writes its rows and rows less than a span after them: two apart never meet
            assert b.nchunks >= single_scope.COLOURED
            assert np.all(np.diff(b.chunk) >= max(nl.span for nl in b.lists.values()))
        else:
            assert b.nchunks == single_scope.BUFFERED and b._chunk_bufs["force"].shape == (b.nchunks, sim.state.n, 3)
        runs.append(sim)
    assert runs[0].backend.threads == 1 and runs[1].backend.threads == 2
    for field in runs[0].state.arrays:
        assert np.array_equal(runs[0].state.arrays[field], runs[1].state.arrays[field]), field


@pytest.mark.skipif(platform.machine().lower() not in ("x86_64", "amd64", "aarch64", "arm64"), reason="no SIMD ISA known")
@pytest.mark.parametrize("kernel", ["_list_phase1", "_scope_phase1"])  # single-scope's lists, multi-scope's stencil
def test_the_pair_loop_of_a_half_traversal_vectorises(monkeypatch, kernel):
    """The partners' shares go through stack scratch (fisxkit/backends/scratch.py), so LLVM
    vectorises the loop that gathers the partners and evaluates the laws: its IR holds a
    vector square root (1.5x the scalar loop on fluid-box). Written straight to the partners'
    rows, the loop stays scalar."""
    sim = box(12)
    seen = {}
    call = sim.backend._call
    monkeypatch.setattr(sim.backend, "_call", lambda name, env, terms: (seen.setdefault(name, dict(env)), call(name, env, terms)))
    sim.step()
    env = dict(seen["phase1"], i0=0, i1=0, cb=0, own_force=seen["phase1"]["so_force"], buf_force=seen["phase1"]["so_force"],
               cell_lo=sim.backend.cells.cell_start[:-1], cell_hi=sim.backend.cells.cell_start[1:])
    py = getattr(sim.backend.kernels, kernel).py_func
    fresh = numba.njit(fastmath=True, error_model="numpy")(py)  # compiled here, not loaded: its IR can be read
    fresh.compile(tuple(numba.typeof(env[a]) for a in inspect.signature(py).parameters))
    ir = "".join(fresh.inspect_llvm().values())
    assert re.search(r"llvm\.sqrt\.v\d+f64", ir)


def test_buffered_chunks_hold_equal_work_with_listed_faces_counted():
    """Rows near a box's walls list faces, the others none: each phase's chunks are cut to
    equal work (list entries, and its listed faces at SHADOW_WORK each), not to equal rows."""
    sim = from_text("""
        scene: {name: boxed, seed: 9}
        integrator: {step: fixed, dt: 2.0e-4}
        backend: {type: single-scope, skin: 0.1}  # the outer grains, 0.04 from a wall, list its faces
        materials:
          grain: {radius: 0.02, mass: 0.01}
          wall: {radius: 0.01, mass: 1.0}
        nodes:
          - {name: box, kind: box, material: wall, size: [0.6, 0.6, 0.6], spacing: 0.1}
          - {name: grains, kind: block, material: grain, size: [0.56, 0.56, 0.56], spacing: 0.04, jitter: 0.002}
        dynamics:
          repulsion: {stiffness: 2.0e3, restitution: 0.9}
          attraction: {range: 0.1, stiffness: 1.0, rest_density: 4.0}
          face: {}
        """, "<boxed>")
    sim.step()
    b, n = sim.backend, sim.state.n
    assert not b.coloured and set(b.chunks) == {0, 1} and 1 in b.plan.shadows and 0 not in b.plan.shadows
    faces = b._slists["fl_end"] - b._slists["fl_start"][:n]
    assert faces.sum() > 0 and (faces == 0).mean() > 0.5  # the rows by the walls list faces, most rows none
    for phase, with_faces in ((0, False), (1, True)):
        nl = b.lists[b.plan.half(phase)]
        work = nl.end - nl.start[:n] + single_scope.ROW_WORK + (single_scope.SHADOW_WORK * faces if with_faces else 0)
        bounds = b.chunks[phase]
        assert bounds[0] == 0 and bounds[-1] == n and np.all(np.diff(bounds) >= 0)
        per_chunk = np.add.reduceat(work, bounds[:-1])  # no chunk is empty here
        assert per_chunk.max() <= work.sum() / b.nchunks + work.max(), (phase, per_chunk)
    assert not np.array_equal(b.chunks[0], b.chunks[1])


def test_float32_storage_stays_within_its_error_of_float64():
    a, b = box(20), box(20, precision="float32")
    for _ in range(50):
        a.step()
        b.step()
    assert b.backend._sorted["position"].dtype == np.float32
    # measured: 4e-9 of the box (18 m) in position, 8e-9 relative in kinetic energy after 50 steps
    assert np.abs(a.positions - b.positions).max() < 4e-8 * 18.0
    assert abs(b.kinetic_energy() / a.kinetic_energy() - 1) < 8e-8
    assert np.abs(a.positions - b.positions).max() > 0  # the float32 path ran


def test_small_scenes_run_on_one_thread():
    small, large = box(8), box(20)
    small.step()
    assert numba.get_num_threads() == 1
    large.step()
    assert numba.get_num_threads() == large.backend.threads


@pytest.mark.parametrize("key, value, message", [
    ("precision", "float16", "key 'precision': expected one of: float64, float32; got 'float16'"),
    ("skin", 0, "key 'skin': expected a value > 0"),
])
def test_bad_list_parameters_are_scene_problems(key, value, message):
    text = box_yaml(5).replace("backend: {type: single-scope, threads: 0}",
                               f"backend: {{type: single-scope, {key}: {value}}}")
    with pytest.raises(SceneError, match=message.replace("(", r"\(")):
        from_text(text, "<box>")


@numba.njit(cache=True)
def _unlisted_contacts(pos, node, verts, verts_node, reach, start, end, items):
    """(row, face or segment) pairs within ``reach`` (a row neither one of its vertices nor of
    its node: no self-contact) missing from the row's list, and how many pairs are within
    reach; ``verts``: the faces' vertex triples or the segments' pairs."""
    missing, within = [(0, 0)][:0], 0
    for i in range(pos.shape[0]):
        for f in range(verts.shape[0]):
            a, b, c = verts[f, 0], verts[f, 1], verts[f, verts.shape[1] - 1]
            if i == a or i == b or i == c or verts_node[f] == node[i]:
                continue
            if verts.shape[1] == 3:
                x, y, z = closest_on_triangle(pos[i, 0], pos[i, 1], pos[i, 2], pos[a, 0], pos[a, 1], pos[a, 2],
                                              pos[b, 0], pos[b, 1], pos[b, 2], pos[c, 0], pos[c, 1], pos[c, 2])[:3]
            else:
                x, y, z = closest_on_segment(pos[i, 0], pos[i, 1], pos[i, 2], pos[a, 0], pos[a, 1], pos[a, 2],
                                             pos[b, 0], pos[b, 1], pos[b, 2])[:3]
            if (pos[i, 0] - x) ** 2 + (pos[i, 1] - y) ** 2 + (pos[i, 2] - z) ** 2 < reach * reach:
                within += 1
                if not np.any(items[start[i]:end[i]] == f):
                    missing.append((i, f))
    return missing, within


def _step_checking_lists(reused, fresh, steps, verts, lists):
    """Step both runs; after each step, every contact the force pass had (the positions it
    found) is in its row's list. Returns the contacts counted over the steps."""
    contacts = 0
    for step in range(steps):
        before = reused.state.position.copy()
        reused.step()
        fresh.step()
        b = reused.backend
        order = b.cells.order
        missing, within = _unlisted_contacts(before[order], reused.state.node[order], b.cells.rank[b._shadow[verts]],
                                             b._shadow[f"{verts}_node"], b.shadow_reach(reused.state),
                                             *(b._slists[f"{lists}_{k}"] for k in ("start", "end", "items")))
        assert not missing, (step, missing[:5])
        contacts += within
    return contacts


def test_face_contacts_with_reused_lists_match_a_fresh_list_every_step():
    # fluid-container: the faces' reach (1.5) is below the lists' (attraction, 2.0), so the
    # faces' lists must keep their own margin; a wide skin lets the particles fall far from
    # where they were listed before a rebuild. Every step, every contact is in its row's list.
    def container(**backend):
        extra = "".join(f", {k}: {v}" for k, v in backend.items())
        return from_text(box_yaml(8, "fluid-container").replace(
            "backend: {type: single-scope, threads: 0}", f"backend: {{type: single-scope{extra}}}"), "<container>")
    reused, fresh = container(skin=1.0), container(skin=1e-7)
    contacts = _step_checking_lists(reused, fresh, 120, "tri", "fl")
    b = reused.backend
    assert b.verlet.shadow_cutoff == pytest.approx(b.shadow_reach(reused.state) + b.verlet.skin * b.reach(reused.state))
    assert contacts > 1000 and b.describe()["neighbour_lists"]["rebuilds"] < 30
    assert np.abs(fresh.positions - reused.positions).max() < 1e-10
    assert np.abs(fresh.velocities).max() > 1.0  # it moved: falling on the container's floor


def test_cylinder_contacts_with_reused_lists_are_every_step_in_the_rows_lists():
    # a free chain struck from all sides by balls fast for the skin: every contact of every step
    # is in its row's list of segments, and the run is that of a fresh list every step
    rng = np.random.default_rng(8)
    balls = [[float(0.9 * x), float(0.35 * np.cos(a)), float(0.35 * np.sin(a))]
             for x, a in zip(rng.uniform(-1, 1, 16), rng.uniform(0, 6.3, 16))]
    speeds = [[0.0, -3 * p[1] / 0.35, -3 * p[2] / 0.35] for p in balls]

    def chain(skin):
        return from_text(f"""
            scene: {{name: chain}}
            time: {{frame_time: 0.01}}
            integrator: {{step: fixed, dt: 1.0e-4}}
            backend: {{type: single-scope, skin: {skin}}}
            materials: {{rod: {{radius: 0.03, mass: 1.0}}, ball: {{radius: 0.05, mass: 0.2}}}}
            nodes:
              - {{name: rod, kind: particles, material: rod, points: [[-1, 0, 0], [-0.3, 0, 0], [0.3, 0, 0], [1, 0, 0]],
                 cylinders: [[0, 1], [1, 2], [2, 3]]}}
              - {{name: balls, kind: particles, material: ball, points: {balls}, velocities: {speeds}}}
            dynamics:
              repulsion: {{stiffness: 1.0e5, restitution: 1.0}}
              cylinder: {{}}
            """.replace("\n            ", "\n"), "<chain>")
    reused, fresh = chain(1.0), chain(1e-7)
    contacts = _step_checking_lists(reused, fresh, 1500, "seg", "sl")
    assert contacts > 300 and reused.backend.describe()["neighbour_lists"]["rebuilds"] < 300, (contacts, reused.backend.describe()["neighbour_lists"])
    assert np.abs(fresh.positions - reused.positions).max() < 1e-10
    assert np.abs(reused.velocities[4:, 1:]).max() > 1.0  # the balls bounced off the chain


def test_a_rebuild_refills_only_the_blocks_that_outgrew_their_slabs(monkeypatch):
    """Squeezing the lowest layers to half their height doubles the lists of the blocks of rows
    that hold them: those blocks (only) are filled again, past the others' slabs, and every list
    stays exact; so do lists rebuilt at a larger and a smaller cutoff (room scaled to its
    volume: most blocks fit)."""
    from fisxkit.backends import verlet
    fills = []
    fill = verlet._fill
    monkeypatch.setattr(verlet, "_fill", lambda *a: fills.append(len(a[12])) or fill(*a))
    rng = np.random.default_rng(11)
    pos = rng.uniform(0, 4, (2000, 3))
    nl = NeighbourList(True)

    def build(p, cut):
        cells = CellList()
        cells.build(p, cut)
        spos = p[cells.order]
        fills.clear()
        nl.build(cells, spos, cut)
        got = [(i, int(j)) for i in range(len(p)) for j in nl.items[nl.start[i]:nl.end[i]]]
        assert len(got) == len(set(got)) and set(got) == {(i, j) for i, j in pairs_within(spos, cut) if j > i}
        return list(fills)

    assert build(pos, 0.7) == [verlet.BUILD_CHUNKS] * 2  # the first build counts, then fills every block
    assert build(pos, 0.7) == [verlet.BUILD_CHUNKS]
    grown = build(pos, 0.9)  # room for twice the entries (the volume's); a new grid puts other rows in a block
    assert len(grown) == 1 or grown[1] < verlet.BUILD_CHUNKS / 2, grown
    build(pos, 0.7)
    assert build(pos, 0.7) == [verlet.BUILD_CHUNKS]
    squeezed = pos.copy()
    squeezed[pos[:, 2] < 1.0, 2] *= 0.5
    refilled = build(squeezed, 0.7)
    assert len(refilled) == 2 and 0 < refilled[1] < verlet.BUILD_CHUNKS / 2, refilled
    build(squeezed, 0.5)


def _rung(skin):
    return round(4 * np.log2(skin / 0.1))


@pytest.mark.parametrize("drift", [1e-4, 1e-3, 1e-2, 0.05])
def test_a_tuned_skin_settles_where_a_step_costs_least(drift):
    """A particle drifting ``drift`` reaches a check keeps a list of skin s for s / (2 drift)
    checks: the skin settles within a rung of the ladder's least (1 + s)^3 (1 + REBUILD_COST /
    steps per list), moving at most a factor 2 a rebuild; a given skin never moves."""
    from fisxkit.backends import verlet
    ladder = 0.1 * 2.0 ** (np.arange(verlet.RUNGS[0], verlet.RUNGS[1] + 1) / 4)
    best = ladder[np.argmin((1 + ladder) ** 3 * (1 + verlet.REBUILD_COST * 2 * drift / ladder))]
    for tuned in (True, False):
        v = Verlet() if tuned else Verlet(0.05)
        assert v.tuned == tuned and v.skin == 0.05
        pos = np.zeros((3, 3))
        skins = []
        for _ in range(4000):
            pos[1, 0] += drift
            if v.stale(pos, 1.0, key=0):
                v.built(pos, 1.0, key=0)
                skins.append(v.skin)
        assert all(0.5 <= b / a <= 2.0 for a, b in zip(skins, skins[1:]))
        assert abs(_rung(v.skin) - _rung(best if tuned else 0.05)) <= 1, (skins, best)
        assert v.describe()["skin_tuned"] == tuned


def test_rebuilds_the_rows_forced_do_not_tune_the_skin():
    v = Verlet()
    pos = np.zeros((3, 3))
    for key in range(20):  # new rows every check: nothing says how long a list would last
        assert v.stale(pos, 1.0, key=key)
        v.built(pos, 1.0, key=key)
    assert v.skin == 0.05 and v.per_skin is None


def test_a_run_resumed_from_a_checkpoint_tunes_its_skin_as_the_uninterrupted_one():
    """The tuning goes into checkpoints (JSON); the list in use when one is written is not
    measured, as the resumed run's first list (built for its new rows) is not: both choose the
    same skins after it."""
    import json

    def drift(v, pos, checks, key=0, speed=0.01):
        skins = []
        for _ in range(checks):
            pos[1, 0] += speed
            if v.stale(pos, 1.0, key=key):
                v.built(pos, 1.0, key=key)
            skins.append(v.skin)
        return skins

    full, pos = Verlet(), np.zeros((3, 3))
    drift(full, pos, 200)  # tuned to 0.01 a check
    assert full.skin != Verlet().skin
    drift(full, pos, 100, speed=0.0)  # the list in use at the checkpoint lasts long
    saved = json.loads(json.dumps(full.checkpoint()))
    resumed = Verlet()
    resumed.restore(saved)
    pos[1, 0] += full.skin  # the next check rebuilds in both; slower after (a thinner skin is best)
    pos_resumed = pos.copy()
    after = drift(full, pos, 2000, speed=0.002)
    assert after == drift(resumed, pos_resumed, 2000, key=1, speed=0.002)  # key 1: new rows, a list of its own
    assert len(set(after)) > 1  # the skin did move after the checkpoint
    with pytest.raises(ValueError, match="not a skin tuning"):
        Verlet().restore({"rung": 99, "per_skin": 1.0})
