"""Controllers that change the scene while it runs: emitters, sinks, vectored impulses, held
temperatures and time-dependent parameters."""
import math

import numpy as np
import pytest

from conftest import scene
from fisxkit.errors import SceneError
from fisxkit.runner import Runner
from fisxkit.scene.schema import validate
from fisxkit.signal import parse
from fisxkit.simulation import from_text

pytestmark = pytest.mark.usefixtures("backend")  # every test on every backend (conftest.py)

STREAM = """
    scene: {{name: stream, seed: {seed}}}
    time: {{frames: {frames}, frame_time: 0.01}}
    integrator: {{method: {method}, step: fixed, dt: 0.0013}}
    materials: {{w: {{radius: 0.01}}}}
    dynamics:
      repulsion: {{stiffness: 1.0e3}}
      gravity: {{}}
    controllers:
      - {{type: emitter, material: w, {emitter}}}
    {extra}
    """


def stream(emitter="nx: 4, ny: 4, speed: 2.0, position: [0, 0, 1], rate: 800", extra="", seed=0, frames=10,
           method="semi-implicit-euler"):
    return scene(STREAM.format(emitter=emitter, extra=extra, seed=seed, frames=frames, method=method), "stream.yaml")


def test_emitted_count_follows_the_rate_exactly():
    # 800 particles/s in shots of 16: a shot every 0.02 s from t = 0, at steps of 1.3 ms that do
    # not divide the interval; each frame ends holding exactly the shots due by its end
    sim = stream()
    for f in range(1, 11):
        sim.advance_frame()
        assert sim.state.n == 16 * (math.floor(0.01 * f / 0.02 + 1e-9) + 1)
    # each shot is placed where it has flown since its time: the first layer left at t = 0
    first = sim.state.id < 16
    assert np.allclose(sim.state.position[first, 2].mean(), 1 - 2.0 * 0.1 - 0.5 * 9.81 * 0.1 ** 2, atol=2e-3)


def test_bursts_and_stop_window_the_shots():
    sim = stream("nx: 2, ny: 2, speed: 2.0, position: [0, 0, 1], rate: 400, bursts: [[0.015, 0.05]], stop: 0.04")
    sim.run()
    assert sim.state.n == 4 * 2  # shots every 0.01 s: 0.02 and 0.03 are in the burst and before the stop
    assert sim.ctx.ledger["emitted"] == 8


def test_a_sink_brings_a_steady_state_with_exact_mass_books():
    sim = stream(frames=60, extra="""
      - {type: sink, min: [-1, -1, 0.5], max: [1, 1, 1.5], remove: outside}""")
    counts = []
    mass0 = sim.state.mass.sum()
    seen_max = -1
    gone = set()
    for _ in range(60):
        before = set(sim.state.id.tolist())
        sim.advance_frame()
        ids = sim.state.id
        now = set(ids.tolist())
        assert len(now) == len(ids)  # unique
        assert not (now & gone)  # a removed id never comes back
        new = now - before
        assert not new or min(new) > seen_max  # fresh ids only
        seen_max = max(seen_max, ids.max(initial=-1))
        gone |= before - now
        counts.append(sim.state.n)
    # the fall from z = 1 to 0.5 takes 0.2 s (v0 = 2 m/s, g): in the last 0.3 s the count only
    # swings by the shots in flight between removals
    assert max(counts[-30:]) - min(counts[-30:]) <= 16
    led = sim.ctx.ledger
    assert led["removed"] > 200 and led["emitted"] - led["removed"] == sim.state.n
    assert sim.state.mass.sum() - mass0 == pytest.approx(led["emitted_mass"] - led["removed_mass"], rel=1e-12, abs=1e-15)


def test_resumed_run_continues_the_same_emission_sequence(tmp_path):
    emitter = ("shape: circle, nozzle_radius: 0.05, speed: 1.5, rate: 1000, position: [0, 0, 1], "
               "direction: [0.3, 0, -1], spread: 10, velocity_sigma: 0.05")
    extra = """
      - {type: sink, min: [-1, -1, 0.6], max: [1, 1, 1.5], remove: outside}"""
    text = STREAM.format(emitter=emitter, extra=extra, seed=5, frames=30, method="velocity-verlet")

    def run(out, frames, resume=False):
        sim = from_text(__import__("textwrap").dedent(text), "stream.yaml")
        runner = Runner(sim, out)
        runner.prepare(resume=resume)
        runner.run(frames)
        return sim

    full = run(tmp_path / "full", 30)
    run(tmp_path / "cut", 13)
    resumed = run(tmp_path / "cut", 30, resume=True)
    assert full.ctx.ledger["removed"] > 0  # the count went up and down
    assert resumed.ctx.ledger == full.ctx.ledger
    for name, arr in full.state.arrays.items():
        np.testing.assert_array_equal(resumed.state.arrays[name], arr, err_msg=name)
    assert resumed.state.next_id == full.state.next_id


def shot_positions(seed, shots=3):
    sim = stream("shape: circle, nozzle_radius: 0.06, speed: 2.0, rate: 1000, position: [0, 0, 1]", seed=seed)
    ctl = sim.controller_list[0]
    return [ctl.shot(sim.ctx, k, ctl.interval * k)[0] for k in range(shots)]


def test_circular_nozzle_orientation_is_reproducible_from_the_seed():
    a, b, c = shot_positions(1), shot_positions(1), shot_positions(2)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
    assert not np.allclose(a[1], c[1])  # another seed, other angles
    assert not np.allclose(a[0], a[1])  # each shot turned anew
    # a turn about the axis: every shot is the same disc (same radii from the axis, same plane)
    for shot in a:
        np.testing.assert_allclose(np.sort(np.hypot(shot[:, 0], shot[:, 1])), np.sort(np.hypot(a[0][:, 0], a[0][:, 1])),
                                   atol=1e-12)
        np.testing.assert_allclose(shot[:, 2], 1.0, atol=1e-12)
    assert len(a[0]) == 37  # the hexagonal lattice points within 3 spacings of the axis


def test_tetrahedron_shape_is_a_regular_cluster():
    sim = stream("shape: tetrahedron, layers: 2, speed: 1.0, rate: 100, position: [0, 0, 1]")
    pts = sim.controller_list[0].local
    d = np.linalg.norm(pts[:, None] - pts[None], axis=2)[np.triu_indices(4, 1)]
    np.testing.assert_allclose(d, 0.02, rtol=1e-12)  # four particles, all pairs one diameter apart


BODY = """
    scene: {{name: body}}
    time: {{frames: {frames}, frame_time: 0.05}}
    integrator: {{method: velocity-verlet, step: fixed, dt: 1.0e-4}}
    materials: {{m: {{radius: 0.05, mass: 1.0}}}}
    nodes:
      - {{name: body, kind: particles, material: m, masses: [1.0, 2.0, 1.5],
         points: [[0.5, 0, 0], [-0.25, 0.433013, 0], [-0.25, -0.433013, 0]],
         velocities: {velocities},
         binders: {{connect: pairs, pairs: [[0, 1], [1, 2], [2, 0]], stiffness: 1.0e5, damping: 0.0}}}}
    dynamics:
      binders: {{}}
    controllers:
      - {{type: impulse, nodes: [/body], {impulse}}}
    """


def test_vectored_impulse_changes_momentum_by_exactly_the_impulse():
    # 0.7 N s over 0.0123 s from t = 0.0051: the window's ends fall inside steps
    sim = scene(BODY.format(frames=2, velocities="[[0, 0, 0], [0, 0, 0], [0, 0, 0]]",
                            impulse="impulse: 0.7, duration: 0.0123, start: 0.0051, direction: [1, 2, 2]"))
    p0 = sim.momentum()
    sim.run()
    np.testing.assert_allclose(sim.momentum() - p0, 0.7 * np.array([1, 2, 2]) / 3, rtol=0, atol=1e-12)


def test_body_frame_thrust_turns_with_the_body():
    # the triangle spins at w = 2 rad/s about z; a thrust of 1 N fixed along the body's initial x
    # axis gives momentum F / w (sin wT, 1 - cos wT, 0), where a world-fixed one gives (F T, 0, 0)
    w, T = 2.0, 1.0
    pts = np.array([[0.5, 0, 0], [-0.25, 0.433013, 0], [-0.25, -0.433013, 0]])
    m = np.array([1.0, 2.0, 1.5])
    pts -= (m[:, None] * pts).sum(0) / m.sum()
    vel = np.cross([0, 0, w], pts).tolist()
    for frame, expect in (("body", np.array([math.sin(w * T), 1 - math.cos(w * T), 0]) / w),
                          ("world", np.array([T, 0, 0]))):
        text = BODY.format(frames=20, velocities=vel, impulse=f"force: 1.0, frame: {frame}, direction: [1, 0, 0]")
        text = text.replace("points: [[0.5, 0, 0], [-0.25, 0.433013, 0], [-0.25, -0.433013, 0]]",
                            f"points: {pts.tolist()}")
        sim = scene(text)
        sim.run()
        np.testing.assert_allclose(sim.momentum(), expect, atol=2e-3 * T)
        np.testing.assert_allclose(sim.controller_list[0].delivered, sim.momentum(), atol=1e-12)


def test_impulse_magnitude_may_follow_time_and_a_field():
    sim = scene(BODY.format(frames=4, velocities="[[0, 0, 0], [0, 0, 0], [0, 0, 0]]",
                            impulse="force: {keyframes: [[0, 0], [0.1, 2], [0.1, 0]]}, distribute: equal, "
                                    "direction: [1, 0, 0]"))
    p0 = sim.momentum()
    sim.run()
    np.testing.assert_allclose(sim.momentum() - p0, [0.1, 0, 0], atol=1e-12)  # the ramp's area, 0.1 N s


HOT = """
    scene: {name: plate}
    time: {frames: 10, frame_time: 0.01}
    integrator: {step: fixed, dt: 1.0e-3}
    materials:
      metal: {radius: 0.05, mass: 1.0, heat_capacity: 1.0, conductance: 5.0, temperature: 300}
    nodes:
      - {name: heater, kind: particles, material: metal, fixed: true, points: [[0, 0, 0]]}
      - {name: rod, kind: particles, material: metal, fixed: true, points: [[0.15, 0, 0], [0.3, 0, 0]]}
    dynamics:
      repulsion: {}
      thermal: {hold_fixed: false}
    controllers:
      - {type: hold-temperature, nodes: [/heater], temperature: {function: exponential, start: 400, end: 350, tau: 0.05}}
    """


def test_held_temperature_is_kept_and_heats_the_neighbours():
    sim = scene(HOT)
    s = sim.state
    sim.run()
    assert s.temperature[0] == pytest.approx(350 + 50 * math.exp(-0.1 / 0.05))
    assert 300 < s.temperature[2] < s.temperature[1] < s.temperature[0]  # heat flows down the rod


def test_signal_forms_and_their_exact_integrals():
    step = parse({"keyframes": [[0, 1], [1, 1], [1, 3], [2, 5]]})
    assert (step(0.5), step(1.0), step(1.5), step(9)) == (1.0, 3.0, 4.0, 5.0)
    assert step.integral(0, 2) == 5.0 and step.integral(0.5, 1.5) == 2.25 and step.integral(-1, 3) == 11.0
    sine = parse({"function": "sine", "mean": 1, "amplitude": 2, "period": 0.7, "phase": 30})
    t = np.linspace(0.2, 1.3, 200001)
    assert sine.integral(0.2, 1.3) == pytest.approx(np.trapezoid([sine(x) for x in t], t), rel=1e-9)
    assert parse(3).integral(1, 2) == 3.0
    for name in ([], {}, 3):  # a function named by a list or mapping is refused, not a TypeError
        with pytest.raises(ValueError, match=r"expected a number, \{keyframes: .*; got \{.function.: "):
            parse({"function": name})


@pytest.mark.parametrize("entry,message", [
    ("{type: emitter, material: w, shape: circle}", "controllers[0] (emitter): key 'shape': shape circle needs nozzle_radius"),
    ("{type: emitter, material: x}", "controllers[0] (emitter): key 'material': unknown material 'x'; declared: w"),
    ("{type: emitter, material: w, speed: 0.5, rate: 10000}",
     "controllers[0] (emitter): key 'rate': shots would overlap: at 10000 particles/s and speed 0.5 m/s they leave "
     "0.0008 m apart, less than the spacing 0.02 m; lower the rate or raise the speed"),
    ("{type: emitter, material: w, speed: {keyframes: [[0, 1], [1, 2]]}}",
     "controllers[0] (emitter): key 'speed': a continuous stream (no rate) needs a constant speed > 0; give a rate "
     "(particles/s) for a varying speed"),
    ("{type: emitter, material: w, layers: 3}", "controllers[0] (emitter): key 'layers': layers applies to shape "
     "tetrahedron, not rectangle"),
    ("{type: emitter, material: w, shape: tetrahedron, speed: 0, rate: 100}",
     "controllers[0] (emitter): key 'rate': shots would overlap: at 100 particles/s and speed 0 m/s they leave 0 m "
     "apart, less than the shot depth plus spacing 0.0363 m; lower the rate or raise the speed"),
    ("{type: emitter, material: w, shape: node, source: /emitter}",
     "controllers[0] (emitter): key 'source': expected a scene node (its particles at the start set the shot), got "
     "'/emitter'; scene nodes: none"),
    ("{type: emitter, material: w, speed: {keyframes: [[1, 1], [0, 2]]}}",
     "controllers[0] (emitter): key 'speed': keyframes: times must not decrease, got [1.0, 0.0] (values in m/s)"),
    ("{type: emitter, material: w, temperature: 300}",
     "controllers[0] (emitter): key 'temperature': emitting at a temperature needs the thermal dynamic; declare it "
     "under dynamics"),
    ("{type: sink, min: [0, 0, 0], max: [1, 1, 1], materials: [water]}",
     "controllers[0] (sink): key 'materials': unknown material water; declared: w"),
    ("{type: impulse, direction: [1, 0, 0], impulse: 2.0}",
     "controllers[0] (impulse): key 'impulse': an impulse needs its duration (s)"),
    ("{type: impulse, direction: [0, 0, 0], force: 1}", "controllers[0] (impulse): key 'direction': direction must not be zero"),
    ("{type: impulse, direction: [1, 0, 0], force: {function: cosine}}",
     "controllers[0] (impulse): key 'force': expected a number, {keyframes: [[t, value], ...]}, {function: sine, mean, "
     "amplitude, period, phase} or {function: exponential, start, end, tau}; got {'function': 'cosine'} (values in N)"),
    ("{type: impulse, nodes: [/wing], direction: [1, 0, 0], force: 1}",
     "controllers[0] (impulse): key 'nodes': unknown node /wing; declared: none"),
    ("{type: hold-temperature, temperature: 300}",
     "controllers[0] (hold-temperature): key 'type': needs the particle field temperature, which thermal brings; "
     "declare it under dynamics"),
])
def test_bad_controller_parameters_fail_validation_clearly(entry, message):
    text = ("scene: {name: bad}\nmaterials: {w: {radius: 0.01}}\ndynamics: {repulsion: {}}\n"
            f"controllers:\n  - {entry}\n")
    with pytest.raises(SceneError) as err:
        validate(text, "bad.yaml")
    assert str(err.value).startswith("bad.yaml:5:")
    assert str(err.value).split(": ", 1)[1] == message


def test_node_surface_emitter_shoots_from_each_particle_of_its_source():
    text = STREAM.format(emitter="shape: node, source: /ring, speed: 0.5, rate: 300, direction: [0, 0, 1]",
                         extra="", seed=0, frames=1, method="semi-implicit-euler")
    text = text.replace("    dynamics:", """    nodes:
      - {name: ring, kind: particles, material: w, fixed: true, points: [[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]]}
    dynamics:""")
    sim = scene(text)
    sim.run()  # shots of 3 every 0.01 s: at 0 and at 0.01 (the frame's end)
    s = sim.state
    shot = s.node == sim.ctx.node_paths.index("/emitter")
    assert shot.sum() == 6
    first = s.id[shot] < 6
    # the first shot left 0.02 m (a diameter) above each ring particle at 0.5 m/s, 0.01 s ago
    np.testing.assert_allclose(s.position[shot][first][:3, :2], [[0, 0], [0.1, 0], [0, 0.1]], atol=1e-12)
    np.testing.assert_allclose(s.position[shot][first][:3, 2], 0.02 + 0.5 * 0.01 - 0.5 * 9.81 * 0.01 ** 2, atol=2e-4)


def test_accuracy_report_matches_particles_by_id_when_sinks_remove_some(tmp_path):
    path = tmp_path / "stream.yaml"
    path.write_text(__import__("textwrap").dedent(STREAM.format(
        emitter="nx: 2, ny: 2, speed: 2.0, position: [0, 0, 1], rate: 400", seed=0, frames=30, method="semi-implicit-euler",
        extra="\n      - {type: sink, min: [-1, -1, 0.6], max: [1, 1, 2], remove: outside}")))
    from fisxkit.report import accuracy
    rows = accuracy(path, tmp_path / "report", rungs=2, repeats=1, frames=30)
    assert all(r["status"] == "ok" for r in rows)
    euler = [r for r in rows if r["integrator"] == "semi-implicit-euler" and r["step"] == "fixed"]
    # free fall: semi-implicit Euler's error, dt g t / 2, halves with dt (Verlet is exact here)
    assert euler[1]["position_end"] / euler[0]["position_end"] == pytest.approx(0.5, rel=0.1)


def test_particle_budget_and_emitter_limit_skip_whole_shots():
    sim = scene(STREAM.format(emitter="nx: 4, ny: 4, speed: 2.0, position: [0, 0, 1], rate: 800",
                              extra="", seed=0, frames=10, method="semi-implicit-euler")
                .replace("scene: {name: stream, seed: 0}", "scene: {name: stream, seed: 0, max_particles: 40}"))
    sim.run()  # 6 shots of 16 are due by 0.1 s; the budget of 40 holds two
    ctl = sim.controller_list[0]
    assert sim.state.n == 32 and ctl.state() == {"done": 6, "emitted": 32, "skipped": 4}
    limited = stream("nx: 4, ny: 4, speed: 2.0, position: [0, 0, 1], rate: 800, max_particles: 50")
    limited.run()
    assert limited.state.n == 48  # a fourth shot would pass the emitter's own limit


def test_a_controller_may_select_the_node_an_emitter_fills():
    text = ("scene: {name: bad}\nmaterials: {w: {radius: 0.01}}\ndynamics: {repulsion: {}, thermal: {}}\n"
            "controllers:\n  - {type: emitter, material: w, name: jet}\n"
            "  - {type: hold-temperature, nodes: [/jet], temperature: 300}\n"
            "  - {type: hold-temperature, nodes: [/jets], temperature: 300}\n")
    with pytest.raises(SceneError) as err:
        validate(text, "bad.yaml")
    assert str(err.value) == ("bad.yaml:7:30: controllers[2] (hold-temperature): key 'nodes': unknown node /jets; "
                              "declared: /jet; did you mean '/jet'?")


@pytest.mark.parametrize("method,exact", [("semi-implicit-euler", False), ("velocity-verlet", True), ("forest-ruth", True)])
def test_a_thrust_enters_the_integrator_like_any_force(method, exact):
    """One free 0.1 kg particle under a constant 1 N thrust: Verlet integrates a constant force
    exactly (x = F t^2 / 2m), semi-implicit Euler to first order; the momentum is exact in both."""
    sim = scene(f"""
        scene: {{name: thrust}}
        time: {{frames: 3, frame_time: 0.02}}
        integrator: {{method: {method}, step: fixed, dt: 1.0e-2}}
        materials: {{m: {{radius: 0.05, mass: 0.1}}}}
        nodes:
          - {{name: p, kind: particles, material: m, points: [[0, 0, 0]]}}
        dynamics:
          repulsion: {{}}
        controllers:
          - {{type: impulse, nodes: [/p], direction: [1, 0, 0], force: 1.0}}
        """)
    sim.run()
    assert sim.velocities[0, 0] == pytest.approx(0.6, abs=1e-12)
    x = sim.positions[0, 0]
    if exact:
        assert x == pytest.approx(0.5 * 10.0 * 0.06 ** 2, abs=1e-12)
    else:
        assert x == pytest.approx(10.0 * 0.01 ** 2 * (1 + 2 + 3 + 4 + 5 + 6), abs=1e-12)  # x += dt v after v += dt F/m


def test_an_impulse_may_act_on_particles_an_emitter_makes_later():
    sim = stream("nx: 2, ny: 2, speed: 1.0, position: [0, 0, 1], rate: 200",
                 extra="""
      - {type: impulse, materials: [w], direction: [1, 0, 0], force: 2.0}""")
    sim.run()
    s = sim.state
    older = s.id < s.next_id - 4  # all but the shot emitted at the last step's end
    assert older.sum() == 20 and np.all(s.velocity[older, 0] > 0) and np.all(s.velocity[~older, 0] == 0)
    # the whole thrust went into the emitted particles: 2 N over 0.1 s, less the last step's
    np.testing.assert_allclose(sim.momentum()[0], sim.controller_list[1].delivered[0], rtol=1e-12)
