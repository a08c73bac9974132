"""Wall friction: the skin-friction law against its analytic deceleration, faces and cylinders,
momentum, per-wall coefficients, and that it never acts between two particles."""
import numpy as np
import pytest

from conftest import scene
from fisxkit.errors import SceneError

pytestmark = pytest.mark.usefixtures("backend")

R = 0.01  # the ball's radius (m)


def _slide(floor="[[-1, -1, -0.002], [3, -1, -0.002], [-1, 3, -0.002]], faces: [[0, 1, 2]]",
           friction="wall-friction: {skin_friction: 0.01}", wall="", balls="[[0, 0, 0.0098]]",
           velocities="[[2.0, 0, 0]]", fixed="true", gravity="gravity: {}", geometry="face: {}"):
    return scene(f"""
        scene: {{name: slide}}
        time: {{frames: 50, frame_time: 0.02}}
        integrator: {{method: semi-implicit-euler, step: fixed, dt: 1.0e-4}}
        materials:
          ball: {{radius: {R}, density: 1000}}
          wall: {{radius: 0.002, mass: 1.0{wall}}}
        nodes:
          - {{name: floor, kind: particles, material: wall, fixed: {fixed}, points: {floor}}}
          - {{name: ball, kind: particles, material: ball, points: {balls}, velocities: {velocities}}}
        dynamics:
          repulsion: {{stiffness: 1.0e4, restitution: 0.0}}
          {gravity}
          {geometry}
          {friction}
        """)


def _ball(sim):
    return ~sim.state.fixed if sim.state.fixed.any() else slice(None)


@pytest.mark.parametrize("cf", [0.01, 0.002])
def test_a_ball_sliding_on_a_face_decelerates_as_the_quadratic_law_says(cf):
    """dv/dt = -C_f v^2 / (4 r): v(t) = v0 / (1 + C_f v0 t / (4 r)), along the floor only."""
    sim = _slide(friction=f"wall-friction: {{skin_friction: {cf}}}")
    ball = ~sim.state.fixed
    for frame in range(1, 6):
        for _ in range(10):
            sim.advance_frame()
        t = sim.state.time
        v = sim.state.velocity[ball][0]
        assert v[0] == pytest.approx(2.0 / (1 + cf * 2.0 * t / (4 * R)), rel=2e-5)
        assert abs(v[1]) < 1e-12 and abs(v[2]) < 1e-9  # tangential: it neither lifts nor pushes the ball sideways
    assert sim.state.position[ball][0, 2] == pytest.approx(R - 9.81 * sim.state.mass[ball][0] / 1e4, rel=1e-3)
    from fisxkit_plugins.kernels import wall_friction
    # explicit stability of the linearised drag, dv/dt = -(C_f / 4r) |v| v: rate C_f v / (2r),
    # stable below 4r / (C_f v); |v_t| may be twice the fastest speed against a moving wall
    limit = wall_friction.time_step(sim.state, {}, {})["friction"]
    assert limit == pytest.approx(0.5 * 4 * R / (cf * np.linalg.norm(sim.state.velocity[ball][0])), rel=1e-12)


def test_a_ball_sliding_along_a_cylinder_decelerates_by_the_same_law():
    rest = R - 1000 * 4 / 3 * np.pi * R ** 3 * 9.81 / 1e4  # on the rod along x (axis z = -0.002, radius 0.002)
    sim = _slide(floor="[[-1, 0, -0.002], [3, 0, -0.002]], cylinders: [[0, 1]]", geometry="cylinder: {}",
                 balls=f"[[0, 0, {rest}]]")
    ball = ~sim.state.fixed
    for _ in range(50):
        sim.advance_frame()
    t = sim.state.time
    assert sim.state.position[ball][0, 2] == pytest.approx(rest, abs=1e-9)
    assert sim.state.velocity[ball][0, 0] == pytest.approx(2.0 / (1 + 0.01 * 2.0 * t / (4 * R)), rel=2e-5)


def test_the_stress_is_the_fluids_own_whatever_the_walls_mass():
    """The same ball on a free, light triangle and on a fixed one: the same friction force at
    the first contact step (the particle's mass m_A, not the pair's reduced mass)."""
    forces = []
    for fixed in ("true", "false"):
        sim = _slide(fixed=fixed, gravity="", balls="[[0, 0, 0.0095]]", wall=", skin_friction: 0.01")
        sim.backend.forces(sim.state)
        forces.append(sim.state.force[3].copy())
    assert forces[0][0] < 0
    np.testing.assert_allclose(forces[1][0], forces[0][0], rtol=1e-12)


def test_two_cylinders_sliding_past_each_other_feel_no_wall_friction():
    """The law is a particle's against geometry: crossing rods in contact, sliding, exert the
    same forces with and without it."""
    out = []
    for friction in ("wall-friction: {skin_friction: 0.5}", ""):
        sim = scene(f"""
            scene: {{name: rods}}
            integrator: {{step: fixed, dt: 1.0e-4}}
            materials: {{rod: {{radius: 0.05, mass: 1.0}}}}
            nodes:
              - {{name: a, kind: particles, material: rod, points: [[-1, 0, 0], [1, 0, 0]], cylinders: [[0, 1]],
                 velocities: [[1, 0, 0], [1, 0, 0]]}}
              - {{name: b, kind: particles, material: rod, points: [[0.2, -1, 0.095], [0.2, 1, 0.095]],
                 cylinders: [[0, 1]], velocities: [[0, 1, 0], [0, 1, 0]]}}
            dynamics:
              repulsion: {{stiffness: 1.0e5, restitution: 1.0}}
              cylinder-cylinder: {{}}
              cylinder: {{}}
              {friction}
            """)
        sim.backend.forces(sim.state)
        out.append(sim.state.force.copy())
    assert np.abs(out[1]).max() > 0  # they touch
    np.testing.assert_array_equal(out[0], out[1])


def test_a_wall_without_skin_friction_lets_the_ball_slide_freely():
    sim = _slide(wall=", skin_friction: 0.0")
    for _ in range(20):
        sim.advance_frame()
    assert sim.state.velocity[~sim.state.fixed][0, 0] == pytest.approx(2.0, abs=1e-12)


def test_two_particles_sliding_past_each_other_feel_no_wall_friction():
    """Overlapping balls moving apart tangentially, far from the floor: the forces between them
    are exactly those without wall-friction."""
    kw = dict(balls="[[0, 0, 1.0], [0, 0.0, 1.0195]]", velocities="[[1.0, 0, 0], [-1.0, 0, 0]]", gravity="")
    forces = []
    for friction in ("wall-friction: {skin_friction: 0.5}", ""):
        sim = _slide(friction=friction, **kw)
        sim.backend.forces(sim.state)
        forces.append(sim.state.force[~sim.state.fixed].copy())
    assert np.abs(forces[1]).max() > 0  # they do touch
    np.testing.assert_array_equal(forces[0], forces[1])


def test_a_ball_dragging_a_free_face_conserves_momentum():
    """On a free triangle, with no gravity: the friction's reaction goes to the three vertices,
    so the total momentum stays (to round-off) and the face is dragged along."""
    sim = _slide(fixed="false", gravity="", balls="[[0, 0, 0.0095]]")
    s = sim.state
    p0 = sim.momentum()
    for _ in range(10):
        sim.advance_frame()
    face = np.isin(s.node, s.node[0])
    dragged = float(np.sum(s.mass[face] * s.velocity[face, 0]))
    assert dragged > 1e-7  # while they touched (the ball leaves the face: no gravity), x momentum passed over
    assert float(s.mass[~face][0] * (2.0 - s.velocity[~face][0, 0])) == pytest.approx(dragged, rel=1e-9)
    assert np.abs(sim.momentum() - p0).max() < 1e-12 * np.abs(p0).max()


def test_wall_friction_without_faces_or_cylinders_is_refused():
    for geometry in ("", "cylinder-cylinder: {}"):  # between two cylinders the law does not act
        with pytest.raises(SceneError, match=r"'wall-friction' acts only through faces and cylinders, and none is "
                                             r"declared, so it would do nothing"):
            _slide(geometry=geometry, floor="[[-1, 0, -0.002], [3, 0, -0.002]], cylinders: [[0, 1]]")
