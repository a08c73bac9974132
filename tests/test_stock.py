"""Stock geometry generators: closed, consistent meshes; imported meshes; the L-membrane."""
import numpy as np
import pytest

from conftest import scene
from fisxkit_plugins.kernels import stock

MAT = {"radius": 0.05}


def euler_characteristic(faces):
    faces = np.asarray(faces)
    edges = np.unique(np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1), axis=0)
    return len(np.unique(faces)) - len(edges) + len(faces)


def test_box_is_a_closed_outward_surface():
    out = stock.box({"size": (1.0, 0.6, 0.4), "spacing": 0.1}, MAT, None)
    p, f = out["positions"], out["faces"]
    assert euler_characteristic(f) == 2  # a closed sphere-like surface, vertices merged at edges
    a, b, c = p[f[:, 0]], p[f[:, 1]], p[f[:, 2]]
    normals = np.cross(b - a, c - a)
    centres = (a + b + c) / 3
    assert np.all(np.einsum("ij,ij->i", normals, centres) > 0)  # every normal points out
    assert np.sum(np.linalg.norm(normals, axis=1)) / 2 == pytest.approx(2 * (0.6 + 0.4 + 0.24))


def test_tray_funnel_blanket_chain_winged():
    tray = stock.tray({"size": (1.0, 1.0, 0.5), "spacing": 0.1}, MAT, None)
    assert tray["positions"][:, 2].min() == 0.0 and euler_characteristic(tray["faces"]) == 1  # a disc: open
    funnel = stock.funnel({"bottom_radius": 0.1, "top_radius": 0.5, "height": 0.6, "spacing": 0.1}, MAT, None)
    r = np.hypot(funnel["positions"][:, 0], funnel["positions"][:, 1])
    z = funnel["positions"][:, 2]
    np.testing.assert_allclose(r, 0.1 + (0.5 - 0.1) * z / 0.6)
    assert euler_characteristic(funnel["faces"]) == 0  # a tube: open at both ends
    blanket = stock.blanket({"size": (1.0, 0.5, 0), "spacing": 0.1, "faces": True, "cylinders": True}, MAT, None)
    assert len(blanket["positions"]) == 11 * 6 and len(blanket["faces"]) == 2 * 10 * 5
    assert len(blanket["cylinders"]) == 10 * 6 + 11 * 5 + 10 * 5  # rows, columns, diagonals
    chain = stock.chain({"links": 7, "spacing": 0.1}, MAT, None)
    assert len(chain["cylinders"]) == 7 and np.allclose(np.diff(chain["positions"][:, 0]), 0.1)
    winged = stock.winged({"length": 1.0, "spacing": 0.1}, MAT, None)
    span = np.ptp(winged["positions"], axis=0)
    assert span[1] > span[2] and span[0] > 0.9  # wider than tall, nose to tail about one length


def test_l_membrane_first_eigenmode():
    axis, values = stock.l_membrane(16)
    assert values.max() == pytest.approx(1.0)
    x, y = np.meshgrid(axis, axis, indexing="xy")
    assert np.all(values[(x > 0) & (y < 0)] == 0.0)  # the notch of the L
    assert np.all(values[[0, -1], :] == 0.0) and np.all(values[:, [0, -1]] == 0.0)  # clamped edges
    np.testing.assert_allclose(values, values.T[::-1, ::-1], atol=1e-9)  # symmetric about the L's diagonal
    assert np.all(values >= -1e-12)  # the first mode does not change sign


def test_terrain_from_a_height_image(tmp_path):
    img = np.outer(np.linspace(0, 1, 5), np.ones(7))  # rows run top to bottom: top row lowest
    np.save(tmp_path / "h.npy", img)
    out = stock.terrain({"size": (2.0, 1.0, 0), "height": 0.5, "function": "flat", "image": str(tmp_path / "h.npy"),
                         "spacing": 0.1}, MAT, None)
    p = out["positions"]
    assert p[:, 2].max() == pytest.approx(0.5) and p[:, 2].min() == pytest.approx(0.0)
    assert p[p[:, 1].argmax(), 2] == pytest.approx(0.0)  # the image's top row is the far (+y) edge


def test_mesh_file_becomes_particles_faces_and_cylinders(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    sphere = trimesh.creation.icosphere(subdivisions=1, radius=0.5)
    sphere.export(tmp_path / "ball.stl")
    sim = scene(f"""
        scene: {{name: imported}}
        materials: {{skin: {{radius: 0.02, mass: 0.1}}}}
        nodes:
          - {{name: ball, kind: mesh, material: skin, fixed: false, file: {str(tmp_path / 'ball.stl')!r},
             cylinders: true, binders: {{connect: edges}}}}
        dynamics:
          binders: {{stiffness: 100.0}}
          repulsion: {{}}
          face: {{}}
        """)
    assert sim.state.n == len(sphere.vertices)
    assert len(sim.state.tables["faces"]["a"]) == len(sphere.faces)
    assert len(sim.state.tables["cylinders"]["a"]) == len(sphere.edges_unique)
    assert len(sim.state.tables["binders"]["a"]) == len(sphere.edges_unique)


def test_a_face_dynamic_without_faces_is_refused():
    from fisxkit.errors import SceneError
    with pytest.raises(SceneError, match="no node makes faces, so the 'face' dynamic has nothing to act through"):
        scene("""
            scene: {name: empty}
            materials: {m: {radius: 0.1}}
            nodes: [{name: p, kind: particles, material: m, points: [[0, 0, 0]]}]
            dynamics: {repulsion: {}, face: {}}
            """)
