"""The fused, generated kernels against a naive O(N²) NumPy evaluation of each dynamic."""
import inspect
import re
from dataclasses import replace

import numpy as np
import pytest

from conftest import PULL, scene

CLOUD = """
    scene: {name: cloud, seed: 7}
    integrator: {step: fixed, dt: 1.0e-4}
    materials:
      a: {radius: 0.05, mass: 0.2}
      b: {radius: 0.08, mass: 0.7}
    nodes:
      - name: small
        kind: block
        material: a
        size: [0.6, 0.6, 0.6]
        spacing: 0.085
        jitter: 0.03
        velocity_sigma: 0.5
        binders: {connect: within, distance: 0.1, stiffness: 50.0, damping: 0.2}
      - name: large
        kind: block
        material: b
        shape: sphere
        size: [0.5, 0.5, 0.5]
        spacing: 0.13
        jitter: 0.03
        velocity_sigma: 0.5
        transform: {translate: [0.2, 0.1, 0.0]}
      - name: floor
        kind: bed
        material: b
        size: [0.8, 0.8, 0.0]
        transform: {translate: [0, 0, -0.3]}
    dynamics:
      repulsion: {stiffness: 2000.0, restitution: 0.4}
      pair-damping: {damping: 0.3, range: 0.15}
      binders: {}
      gravity: {g: [0.5, -1.0, -9.81]}
"""


@np.errstate(invalid="ignore")  # the diagonal (d = inf) is masked out
def naive_forces(s, model):
    """Every dynamic evaluated alone, directly from its formula, over all pairs."""
    p, v, r, im, m = s.position, s.velocity, s.radius, s.inv_mass, s.mass
    dx = p[:, None, :] - p[None, :, :]
    d = np.linalg.norm(dx, axis=2)
    np.fill_diagonal(d, np.inf)
    u = dx / d[:, :, None]
    vn = np.einsum("ijk,ijk->ij", v[:, None, :] - v[None, :, :], u)
    out = {}
    rep = model.dynamic("repulsion").params
    e = rep["restitution"]
    zeta = -np.log(e) / np.sqrt(np.pi ** 2 + np.log(e) ** 2)
    overlap = r[:, None] + r[None, :] - d
    inv_mu = im[:, None] + im[None, :]
    c = np.where(inv_mu > 0, 2 * zeta * np.sqrt(rep["stiffness"] / np.where(inv_mu > 0, inv_mu, 1)), 0)
    fn = np.where(overlap > 0, rep["stiffness"] * overlap - c * vn, 0.0)
    out["repulsion"] = (fn[:, :, None] * u).sum(axis=1)
    pd = model.dynamic("pair-damping").params
    fd = np.where(d < pd["range"], -pd["damping"] * vn * (1 - d / pd["range"]), 0.0)
    out["pair-damping"] = (fd[:, :, None] * u).sum(axis=1)
    t = s.local_tables()["binders"]
    fb = np.zeros_like(p)
    for a, b, rest, k, cb in zip(t["a"], t["b"], t["rest"], t["stiffness"], t["damping"]):
        x = p[a] - p[b]
        dist = np.linalg.norm(x)
        w = x / dist
        f = -(k * (dist - rest) + cb * np.dot(v[a] - v[b], w)) * w
        fb[a] += f
        fb[b] -= f
    out["binders"] = fb
    out["gravity"] = m[:, None] * np.asarray(model.dynamic("gravity").params["g"])
    return out


@pytest.fixture(scope="module")
def cloud():
    sim = scene(CLOUD)
    for _ in range(3):  # leave the lattice: every pair term active
        sim.step()
    return sim


def test_fused_equals_naive_sum(cloud):
    s = cloud.state
    expected = naive_forces(s, cloud.model)
    cloud.backend.forces(s)
    total = sum(expected.values())
    scale = np.abs(total).max()
    assert np.abs(s.force - total).max() <= 1e-12 * scale
    # every dynamic matters in this cloud, so a missing term would show
    for name, f in expected.items():
        assert np.abs(f).max() > 1e-6 * scale, name


def test_each_dynamic_alone_equals_naive(cloud):
    from fisxkit.diagnose import forces_by_dynamic
    expected = naive_forces(cloud.state, cloud.model)
    for name, force in forces_by_dynamic(cloud).items():
        assert np.abs(force - expected[name]).max() <= 1e-12 * np.abs(expected[name]).max(), name


def test_full_traversal_equals_half(cloud):
    """A phase with an output that has no reaction rule takes the full (i-centric) path."""
    from fisxkit.backends.single_scope import SingleScope
    model = cloud.model
    changed = []
    for d in model.dynamics:
        if d.spec.form == "pair":
            outputs = tuple(replace(o, reaction=None) for o in d.spec.outputs)
            d = replace(d, spec=replace(d.spec, outputs=outputs))
        changed.append(d)
    full_model = replace(model, dynamics=changed)
    state = cloud.state.copy()
    backend = SingleScope(full_model, state, {"threads": 0})
    assert "HALF_phase1 = False" in backend.kernel_source()
    backend.forces(state)
    cloud.backend.forces(cloud.state)
    assert np.abs(state.force - cloud.state.force).max() <= 1e-12 * np.abs(cloud.state.force).max()


def test_one_neighbour_loop_per_phase(cloud):
    src = cloud.kernel_source()
    phases = re.split(r"\ndef ", src)
    phase_fns = [p for p in phases if re.match(r"_scope_phase\d+\(", p)]  # the traversal; drivers schedule it
    assert len(phase_fns) == 1  # repulsion and pair-damping share phase 1
    body = phase_fns[0].split("\n\n\n")[0]
    assert body.count("for b_ in range(") == 1  # one traversal of the partners (in blocks of stack scratch)
    assert body.count("_f0_0(") == body.count("_f1_0(") == 1  # both pair dynamics inside that one loop


def test_momentum_conserved_without_external_field():
    """1,000 particles, repulsion + binders + pair damping, no gravity: 1,000 steps."""
    free_floor = (CLOUD.replace("kind: bed", "kind: block").replace("[0.8, 0.8, 0.0]", "[0.8, 0.8, 0.13]")
                  .replace("[0.6, 0.6, 0.6]", "[0.86, 0.86, 0.86]"))
    sim = scene(free_floor.replace("gravity: {g: [0.5, -1.0, -9.81]}", ""))
    assert sim.state.n >= 1000, sim.state.n
    s = sim.state
    p0 = sim.momentum()
    scale = np.sum(s.mass[:, None] * np.abs(s.velocity))
    for _ in range(1000):
        sim.step()
    assert np.abs(sim.momentum() - p0).max() <= 1e-10 * scale
    assert np.abs(p0).max() > 1e-3 * scale  # a non-trivial momentum was carried


TWO_PHASES = """
scene: {name: two-phases, seed: 3}
integrator: {step: fixed, dt: 1.0e-4}
materials: {m: {radius: 0.05, mass: 0.2}}
nodes:
  - {name: blob, kind: block, material: m, size: [0.5, 0.5, 0.5], spacing: 0.09, jitter: 0.02}
backend: {type: single-scope}
dynamics:
%s"""


def early_pull(tmp_path, monkeypatch, source=PULL, module="early_pull_kernel"):
    """The installed plugins and 'early-pull', a force in the density phase (phase 0), its kernel
    ``module`` (a name of its own for each source: Python imports a module once)."""
    from fisxkit.registry import Registry, registry
    from fisxkit.spec import FORCE, DynamicSpec, Param, Stage
    monkeypatch.syspath_prepend(str(tmp_path))
    (tmp_path / f"{module}.py").write_text(source)
    spec = DynamicSpec(name="early-pull", form="pair", kernel=module, dist="tests",
                       params=(Param("strength", "float", 1.0), Param("range", "float", 0.3)),
                       stages=(Stage(0, "pair", "reach", (FORCE,)),))
    return Registry([*registry().all(), spec])


def test_an_accumulator_two_phases_write_holds_the_sums_of_both(tmp_path, monkeypatch):
    """The first phase to write an accumulator sets it (it is not zeroed before), a later phase
    adds to it: a force of a third-party plugin in the density phase (phase 0) with repulsion in
    phase 1 gives the two forces alone, summed, and a second pass the same again."""
    from fisxkit.simulation import from_text
    reg = early_pull(tmp_path, monkeypatch)
    sims = {}
    for dynamics in (("repulsion", "early-pull"), ("repulsion",), ("early-pull",)):
        sim = from_text(TWO_PHASES % "".join(f"  {d}: {{}}\n" for d in dynamics), "two.yaml", reg)
        sim.forces()
        first = sim.state.force.copy()
        sim.forces()
        assert np.array_equal(sim.state.force, first)
        sims[dynamics] = sim
    both, rep, pull = (sim.state.force for sim in sims.values())
    assert np.abs(rep).max() > 1.0 and np.abs(pull).max() > 1.0
    assert np.abs(both - (rep + pull)).max() < 1e-12 * np.abs(both).max()
    source = inspect.getsource(sims["repulsion", "early-pull"].backend.kernels)
    assert "_set_sorted(n, order, so_force" in source.partition("def phase0(")[2].partition("\n@")[0]
    assert "_scatter_sorted(n, order, so_force" in source.partition("def phase1(")[2].partition("\n@")[0]


def test_a_phase_copies_only_what_no_earlier_phase_copied_or_wrote():
    """The sorted copies are shared by a step's phases: the force phase of a fluid copies the
    velocity and the pseudo-density the density phase wrote, not the positions again."""
    from fisxkit.bench import fluid_box
    k = fluid_box(4, workload="fluid").backend.kernels
    assert k.GATHER_phase0 == ("position", "id")
    assert k.GATHER_phase1 == ("velocity", "radius", "inv_mass", "pseudo_density", "viscosity")


def test_an_accumulator_read_before_it_is_summed_reads_zero(tmp_path, monkeypatch):
    """A phase-0 force that reads the pseudo-density while the density phase sums it reads 0
    (the accumulator is zeroed first, as before every pass), whatever passes came before; the
    force phase copies this pass's sums again."""
    from fisxkit.simulation import from_text
    reg = early_pull(tmp_path, monkeypatch, PULL.replace("strength, range)", "pseudo_density_i, strength, range)")
                     .replace("-strength *", "-strength * (1.0 + pseudo_density_i) *"), "density_pull_kernel")
    text = TWO_PHASES % "  early-pull: {}\n  attraction: {range: 0.2, stiffness: 1.0, rest_density: 4.0}\n"
    sim = from_text(text, "two.yaml", reg)
    k = sim.backend.kernels
    assert "pseudo_density" in k.GATHER_phase0 and "pseudo_density" in k.GATHER_phase1
    assert "position" not in k.GATHER_phase1
    sim.forces()
    first = sim.state.force.copy()
    assert np.abs(sim.state.arrays["pseudo_density"]).max() > 1.0
    sim.forces()
    assert np.array_equal(sim.state.force, first)


def test_a_cell_traversal_picks_out_the_rows_within_the_cutoff_where_its_body_reads_more_than_positions():
    """multi-scope's stencil reaches about six times the pairs within the cutoff: the force
    phase (velocities, radii, masses) computes only those, the density phase (positions alone)
    every row of the cell."""
    from fisxkit.bench import fluid_box
    source = inspect.getsource(fluid_box(4, workload="fluid").backend.kernels)
    scope = {p: source.partition(f"def _scope_phase{p}(")[2].partition("\n@")[0] for p in (0, 1)}
    assert "rows_[m_] = j" in scope[1] and "j = rows_[q_]" in scope[1]
    assert "rows_" not in scope[0]
