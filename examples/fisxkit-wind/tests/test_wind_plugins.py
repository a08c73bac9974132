"""fisxkit-wind's plugins against their laws, through fisxkit.testing's fixtures (fisxkit_scene,
fisxkit_pair_forces): any project with fisxkit installed has them."""
import math

import numpy as np
import pytest

from fisxkit.errors import SceneError

BEADS = """
    scene: {name: beads, seed: 11}
    time: {frames: 1, frame_time: 0.001}
    integrator: {method: semi-implicit-euler, step: fixed, dt: 1.0e-4}
    materials: {bead: {radius: 0.04, mass: 0.01}}
    nodes:
      - {name: cloud, kind: block, material: bead, size: [0.4, 0.4, 0.4], spacing: 0.1, jitter: 0.012,
         velocity_sigma: 0.05}
    dynamics:
      lennard-jones: {epsilon: 1.0e-4, sigma: 0.09, cutoff: 0.225}
"""
# one free particle: k = drag / mass = 20 per second
ONE = """
    scene: {name: one}
    time: {frames: 1, frame_time: 0.01}
    integrator: {method: semi-implicit-euler, step: fixed, dt: 1.0e-3}
    materials: {bead: {radius: 0.04, mass: 0.01}}
    nodes: [{name: p, kind: particles, material: bead, points: [[0, 0, 0]], velocities: [[0, 0, 0]]}]
    dynamics:
      wind-drag: {wind: [2.0, 0.0, -1.0], drag: 0.2}
"""
K = 0.2 / 0.01


def lj_from_the_potential(dx, dy, dz, epsilon, sigma):
    """-grad U for U(r) = 4 epsilon (sigma^12 / r^12 - sigma^6 / r^6), in the separation vector."""
    r2 = dx * dx + dy * dy + dz * dz
    scale = 48.0 * epsilon * sigma ** 12 / r2 ** 7 - 24.0 * epsilon * sigma ** 6 / r2 ** 4
    return scale * dx, scale * dy, scale * dz


def test_lennard_jones_forces_equal_a_naive_sum(fisxkit_scene, fisxkit_pair_forces):
    sim = fisxkit_scene(BEADS, frames=1)
    assert sim.state.n == 64
    assert fisxkit_pair_forces(sim, "lennard-jones") <= 1e-12  # the plugin's own function, over all pairs
    assert fisxkit_pair_forces(sim, "lennard-jones", law=lj_from_the_potential) <= 1e-10


@pytest.mark.parametrize("d, expected", [(0.09 * 2 ** (1 / 6), 0.0),  # the potential's minimum
                                         (0.2, 24e-4 / 0.2 * (0.45 ** 6) * (2 * 0.45 ** 6 - 1)),
                                         (0.226, None)])  # beyond the cutoff: nothing
def test_lennard_jones_between_two_beads(fisxkit_scene, d, expected):
    two = BEADS.replace("{name: cloud, kind: block, material: bead, size: [0.4, 0.4, 0.4], spacing: 0.1, "
                        "jitter: 0.012,\n         velocity_sigma: 0.05}",
                        f"{{name: two, kind: particles, material: bead, points: [[0, 0, 0], [{d!r}, 0, 0]]}}")
    sim = fisxkit_scene(two, frames=0)
    sim.forces()
    f = sim.state.force
    if expected is None:
        assert np.all(f == 0.0)
    else:  # particle 0 sits at -x of particle 1 (its u is -x): F_0 = -f x, F_1 = f x
        # abs: 1e-13 of the force scale 24 epsilon / sigma (at the minimum the force is round-off)
        assert f[0, 0] == pytest.approx(-expected, rel=1e-12, abs=1e-15) and f[1, 0] == -f[0, 0]
        assert np.all(f[:, 1:] == 0.0)


def test_drag_relaxes_a_free_particle_to_the_wind_at_the_rate_c_over_m(fisxkit_scene):
    sim = fisxkit_scene(ONE, frames=0)
    wind, dt = np.array([2.0, 0.0, -1.0]), 1.0e-3
    gaps = []
    for _ in range(200):
        sim.step()
        gaps.append(sim.state.velocity[0] - wind)
    gaps = np.array(gaps)
    n = np.arange(1, 201)[:, None]
    # semi-implicit Euler: each step takes the fraction k dt of the gap
    assert np.abs(gaps - (1.0 - K * dt) ** n * -wind).max() <= 1e-12
    rate = -np.log(gaps[1:, 0] / gaps[:-1, 0]) / dt
    assert np.abs(rate / K - 1.0).max() <= K * dt  # the analytic rate c/m, to the integrator's first order
    t = 0.2
    assert sim.state.velocity[0] == pytest.approx(wind * (1.0 - math.exp(-K * t)), rel=K * dt)


def test_a_gust_changes_the_terminal_velocity_mid_run(fisxkit_scene):
    falling = ONE.replace("wind-drag:", "gravity: {g: [0, 0, -9.81]}\n      wind-drag:") + \
        "    controllers:\n      - {type: gust, gust: [5.0, 1.0, 0.0], start: 1.0, end: 2.0}\n"
    sim = fisxkit_scene(falling, frames=0)
    sink = np.array([0.0, 0.0, -9.81]) / K  # m g / c: what gravity adds to the wind
    seen = {}
    while sim.state.time < 3.0:
        sim.step()
        for when in (0.999, 1.999, 2.999):
            if when not in seen and sim.state.time >= when:
                seen[when] = sim.state.velocity[0].copy()
    assert seen[0.999] == pytest.approx(np.array([2.0, 0.0, -1.0]) + sink, abs=1e-6)
    assert seen[1.999] == pytest.approx(np.array([5.0, 1.0, 0.0]) + sink, abs=1e-6)
    assert seen[2.999] == pytest.approx(np.array([2.0, 0.0, -1.0]) + sink, abs=1e-6)


def test_a_gust_that_ends_before_it_starts_is_refused(fisxkit_scene):
    text = ONE + "    controllers:\n      - {type: gust, gust: [1, 0, 0], start: 0.5, end: 0.5}\n"
    with pytest.raises(SceneError) as info:
        fisxkit_scene(text, frames=0)
    assert [str(p) for p in info.value.problems] == [
        "<test scene>:10:47: controllers[0] (gust): key 'end': the gust must end after it starts (0.5 s), got 0.5 s"]


def test_a_gust_needs_the_wind_drag_dynamic(fisxkit_scene):
    text = ONE.replace("wind-drag: {wind: [2.0, 0.0, -1.0], drag: 0.2}", "gravity: {}") + \
        "    controllers:\n      - {type: gust, gust: [1, 0, 0], end: 1.0}\n"
    with pytest.raises(SceneError) as info:
        fisxkit_scene(text, frames=0)
    assert [str(p) for p in info.value.problems] == [
        "<test scene>:10:5: controllers[0] (gust): a gust changes the wind of the wind-drag dynamic: declare "
        "wind-drag under dynamics"]
