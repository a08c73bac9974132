"""Rendering: pictures of frames, fluid surfaces, the GL probe, and runs that render nothing."""
import subprocess
import sys

import numpy as np
import pytest

from fisxkit.cli import main
from fisxkit.output.vtp import write_vtp
from fisxkit.render import probe as gl
from fisxkit.spec import FieldSpec
from fisxkit.state import State

NO_GL = ("cannot render off-screen: the OpenGL probe crashed (SIGSEGV), as VTK does when no GL library "
         "loads; install Mesa's EGL and software OpenGL (Debian/Ubuntu: apt-get install libegl1 libegl-mesa0 "
         "libgl1-mesa-dri) and, with no display, set VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow")


@pytest.fixture(scope="module")
def has_gl():
    ok, text = gl.probe()
    if not ok:
        pytest.skip(text)


@pytest.fixture
def no_gl(tmp_path, monkeypatch):
    """A machine whose GL libraries do not load: broken libEGL and libOSMesa first on the path,
    so VTK's Render() really crashes (in the probe's subprocess)."""
    libs = tmp_path / "no-gl"
    libs.mkdir()
    for name in ("libEGL.so.1", "libEGL.so", "libGL.so.1", "libOpenGL.so.0", "libGLX.so.0", "libOSMesa.so",
                 "libOSMesa.so.8"):
        (libs / name).write_text("not a library")
    monkeypatch.setenv("LD_LIBRARY_PATH", str(libs))
    monkeypatch.setattr(gl, "_cached", None)
    yield
    gl._cached = None


def frame_file(path, points, radius=0.2, temperature=None, fixed=None, faces=None, velocity=None, t=0.0,
               cylinders=None):
    """Write a fisxkit .vtp frame of particles at ``points``."""
    points = np.asarray(points, float)
    s = State(len(points), (FieldSpec("temperature", unit="K"),) if temperature is not None else ())
    s.arrays["position"][:] = points
    s.arrays["radius"][:] = radius
    s.arrays["id"][:] = np.arange(len(points))
    if temperature is not None:
        s.arrays["temperature"][:] = temperature
    if velocity is not None:
        s.arrays["velocity"][:] = velocity
    if fixed is not None:
        s.arrays["fixed"][:] = fixed
    s.time = t
    path.parent.mkdir(parents=True, exist_ok=True)
    write_vtp(path, s, faces=faces, cylinders=cylinders)
    return path


def run_dir(tmp_path, *frames):
    out = tmp_path / "run"
    for k, kw in enumerate(frames):
        frame_file(out / "frames" / f"frame_{k:05d}.vtp", **kw)
    return out


CAMERA = {"position": (0.0, -6.0, 0.0), "focal_point": (0.0, 0.0, 0.0), "view_up": (0.0, 0.0, 1.0)}
TWO = dict(points=[[-1.0, 0.0, 0.3], [1.0, 0.0, -0.3]], temperature=[400.0, 300.0])


def test_picture_has_the_size_and_particles_where_they_are(has_gl, tmp_path):
    import imageio.v2 as imageio
    from fisxkit.render import render_outdir

    out = run_dir(tmp_path, TWO)
    job = render_outdir(out, {"field": "temperature", "range": [300.0, 400.0], "size": [240, 160],
                              "background": (0.0, 0.0, 0.0), "camera": CAMERA})
    png = out / "render" / "frame_00000.png"
    assert job.pngs == [png]
    image = imageio.imread(png)
    assert image.shape == (160, 240, 3)
    r = job.renderer
    hot, cold, middle = r.project([[-1.0, 0.0, 0.3], [1.0, 0.0, -0.3], [0.0, 0.0, 0.0]]).round().astype(int)
    assert hot[0] < middle[0] < cold[0] and hot[1] < middle[1] < cold[1]  # left and up; right and down
    at = lambda p: image[p[1], p[0]].astype(int)
    assert np.abs(at(hot) - r.colour(400.0)).max() <= 6  # the colour map's hot end
    assert np.abs(at(cold) - r.colour(300.0)).max() <= 6  # its cold end
    assert np.abs(r.colour(400.0) - r.colour(300.0)).max() > 100
    assert at(middle).tolist() == [0, 0, 0]  # background between them
    radius = r.project([[-0.8, 0.0, 0.3]])[0][0] - hot[0]  # a particle radius, in pixels
    for c in (hot, cold):  # a disc of that radius, and background around it
        box = image[c[1] - 2 * int(radius):c[1] + 2 * int(radius) + 1, c[0] - 2 * int(radius):c[0] + 2 * int(radius) + 1]
        assert box.any(axis=2).sum() == pytest.approx(np.pi * radius ** 2, rel=0.15)


def test_sphere_of_particles_gives_a_closed_surface_of_its_area_and_volume(has_gl, tmp_path):
    from vtkmodules.vtkFiltersCore import vtkFeatureEdges, vtkMassProperties
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader
    from fisxkit.render import surface

    r, R = 0.05, 0.5
    g = np.arange(-R, R + 1e-9, 2 * r) + r  # a lattice of spacing 2r, none on the centre
    x = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T
    x = x[np.linalg.norm(x, axis=1) <= R]
    poly = surface.extract(x, np.full(len(x), r))
    edges = vtkFeatureEdges()
    edges.SetInputData(poly)
    edges.BoundaryEdgesOn()
    edges.NonManifoldEdgesOn()
    edges.FeatureEdgesOff()
    edges.ManifoldEdgesOff()
    edges.Update()
    assert poly.GetNumberOfPolys() > 1000 and edges.GetOutput().GetNumberOfCells() == 0  # closed
    mass = vtkMassProperties()
    mass.SetInputData(poly)
    mass.Update()
    assert mass.GetSurfaceArea() == pytest.approx(4 * np.pi * R ** 2, rel=0.1)
    assert mass.GetVolume() == pytest.approx(4 / 3 * np.pi * R ** 3, rel=0.1)
    surface.write(tmp_path / "s.vtp", poly, 1.5)
    reader = vtkXMLPolyDataReader()
    reader.SetFileName(str(tmp_path / "s.vtp"))
    reader.Update()
    assert reader.GetOutput().GetNumberOfPolys() == poly.GetNumberOfPolys()


def test_surface_render_writes_surface_frames_and_series(has_gl, tmp_path):
    g = np.arange(-0.3, 0.31, 0.1)
    block = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T
    out = run_dir(tmp_path, dict(points=block, radius=0.05), dict(points=block + 0.1, radius=0.05, t=0.01))
    assert main(["render", str(out), "--surface", "--size", "64", "48", "--movie", str(tmp_path / "m.gif")]) == 0
    assert sorted(p.name for p in (out / "surface").iterdir()) == ["frame_00000.vtp", "frame_00001.vtp", "series.pvd"]
    assert 'timestep="0.01" group="" part="0" file="frame_00001.vtp"' in (out / "surface" / "series.pvd").read_text()
    import imageio.v2 as imageio
    assert np.asarray(imageio.mimread(tmp_path / "m.gif")).shape[:3] == (2, 48, 64)


def test_render_bad_input_is_one_clear_line(has_gl, tmp_path, capsys):
    assert main(["render", str(tmp_path / "none")]) == 2
    assert capsys.readouterr().err == f"error: no such output folder: {tmp_path / 'none'}\n"
    assert main(["render", str(tmp_path)]) == 2
    assert capsys.readouterr().err == f"error: {tmp_path} has no frames (frames/frame_NNNNN.vtp); run a scene into it first\n"
    out = run_dir(tmp_path, TWO)
    assert main(["render", str(out), "--field", "heat"]) == 2
    assert capsys.readouterr().err == (f"error: unknown field 'heat'; {out / 'frames' / 'frame_00000.vtp'} has: fixed, "
                                       "force, id, mass, material, node, position, radius, speed, temperature, velocity\n")
    assert main(["render", str(out), "--frames", "3:"]) == 2
    assert capsys.readouterr().err == f"error: no frame of {out} (numbers 0..0) is selected by --every 1 --frames 3:\n"
    assert main(["render", str(out), "--movie", "m.avi"]) == 2
    assert capsys.readouterr().err == "error: movie m.avi: expected a file name ending in .mp4 or .gif\n"


def test_no_gl_gives_the_clear_message(no_gl, tmp_path, capsys):
    assert gl.probe() == (False, NO_GL)
    with pytest.raises(gl.NoGLError, match="apt-get install libegl1"):
        gl.require()
    out = run_dir(tmp_path, TWO)
    assert main(["render", str(out)]) == 1
    assert capsys.readouterr().err == f"error: {NO_GL}\n"
    assert not (out / "render").exists()


FALL = """
scene: {name: fall}
time: {frames: 2, frame_time: 0.01}
materials: {m: {radius: 0.1, mass: 2.0}}
nodes:
  - {name: two, kind: particles, material: m, points: [[0, 0, 1], [1, 0, 1]], velocities: [[0.5, 0, 0], [0, 0, 2.0]]}
dynamics:
  gravity: {g: [0, 0, -9.81]}
"""


def test_a_run_without_render_imports_no_vtk_rendering(tmp_path):
    (tmp_path / "fall.yaml").write_text(FALL)
    code = f"""
import sys, fisxkit
from fisxkit.runner import Runner
sim = fisxkit.load_scene({str(tmp_path / 'fall.yaml')!r})
r = Runner(sim, {str(tmp_path / 'out')!r}); r.prepare(); r.run(2)
print(sorted(m for m in sys.modules if m.startswith("vtkmodules.vtkRendering")), "fisxkit.render.scene" in sys.modules)
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[] False"
    assert sorted(p.name for p in (tmp_path / "out" / "frames").iterdir()) == [f"frame_0000{k}.vtp" for k in range(3)]
    assert not (tmp_path / "out" / "render").exists()


def test_a_run_with_render_draws_every_k_frames_and_the_movie(has_gl, tmp_path):
    (tmp_path / "fall.yaml").write_text(FALL + "render: {every: 2, size: [64, 48], movie: fall.mp4, "
                                                "camera: {preset: front, orbit: 90}}\n")
    assert main(["run", str(tmp_path / "fall.yaml"), "--out", str(tmp_path / "out")]) == 0
    assert sorted(p.name for p in (tmp_path / "out" / "render").iterdir()) == ["frame_00000.png", "frame_00002.png"]
    import imageio_ffmpeg
    movie = str(tmp_path / "out" / "fall.mp4")
    assert imageio_ffmpeg.count_frames_and_secs(movie)[0] == 2
    assert next(imageio_ffmpeg.read_frames(movie))["size"] == (64, 48)


def test_a_run_with_render_and_no_gl_stops_before_it_starts(no_gl, tmp_path, capsys):
    (tmp_path / "fall.yaml").write_text(FALL + "render: {}\n")
    assert main(["run", str(tmp_path / "fall.yaml"), "--out", str(tmp_path / "out")]) == 1
    assert capsys.readouterr().err == f"error: {NO_GL}\n"
    assert not (tmp_path / "out" / "frames").exists()


def test_render_section_errors_name_file_line_and_key(tmp_path, capsys):
    (tmp_path / "bad.yaml").write_text(FALL + "render:\n  field: temprature\n  size: [10, 20]\n  range: [5, 1]\n"
                                              "  camera: {preset: diagonal}\n  movie: a.avi\n  colour: red\n")
    assert main(["validate", str(tmp_path / "bad.yaml")]) == 2
    f = tmp_path / "bad.yaml"
    assert capsys.readouterr().err.splitlines() == [
        "error: 6 problems in the scene:",
        f"  {f}:15:3: render: key 'colour': unknown key; expected one of: background, binders, camera, colormap, "
        "every, field, fixed_opacity, fps, movie, range, shadows, size, surface; did you mean 'colormap'?",
        f"  {f}:13:12: render/camera: key 'preset': expected one of: iso, front, side, top; got 'diagonal'",
        f"  {f}:11:3: render: key 'size': expected [width, height], two integers >= 16, got [10, 20]",
        f"  {f}:12:3: render: key 'range': expected [low, high], two numbers with low < high, got [5, 1]",
        f"  {f}:10:3: render: key 'field': unknown field 'temprature'; the frames will have: fixed, force, id, "
        "mass, material, node, position, radius, speed, velocity",
        f"  {f}:14:3: render: key 'movie': expected a file name ending in .mp4 or .gif, got 'a.avi'",
    ]


def test_shadows_sit_at_the_closest_point_of_the_nearest_face(tmp_path):
    from fisxkit.render.frame import read
    from fisxkit.render.shadows import DRAWN, shadows

    # a fixed triangle in z = 0 (radius 0.1 at its corners); free particles above it, beside it, far off
    tri = [[0, 0, 0], [2, 0, 0], [0, 2, 0]]
    free = [[0.5, 0.5, 0.15], [2.1, -0.05, 0.05], [0.5, 0.5, 1.0]]
    path = frame_file(tmp_path / "frame_00000.vtp", tri + free, radius=0.1, fixed=[1, 1, 1, 0, 0, 0],
                      faces=[[0, 1, 2]])
    where, r = shadows(read(path))
    np.testing.assert_allclose(where, [[0.5, 0.5, 0.0], [2.0, 0.0, 0.0]], atol=1e-12)  # interior; corner
    np.testing.assert_allclose(r, [0.1 * DRAWN] * 2)


def test_cylinder_shadows_sit_on_the_segment_with_its_interpolated_radius(tmp_path):
    from fisxkit.render.frame import read
    from fisxkit.render.shadows import DRAWN, shadows

    # a fixed rod from (0,0,0) (radius 0.1) to (2,0,0) (radius 0.3); a free particle (radius 0.1)
    # over its middle, one past its end, one out of reach; a face far below the rod nearer to none
    ends = [[0, 0, 0], [2, 0, 0]]
    free = [[1.0, 0.0, 0.25], [2.35, 0.0, 0.0], [1.0, 0.0, 0.6]]
    radius = np.array([0.1, 0.3, 0.1, 0.1, 0.1])
    path = frame_file(tmp_path / "frame_00000.vtp", ends + free, radius=radius, fixed=[1, 1, 0, 0, 0],
                      cylinders=[[0, 1]])
    where, r = shadows(read(path))
    np.testing.assert_allclose(where, [[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]], atol=1e-12)  # middle; the end
    np.testing.assert_allclose(r, [0.2 * DRAWN, 0.3 * DRAWN])  # the radius interpolated along the rod


def test_fixed_particles_take_the_colour_of_their_own_field(has_gl, tmp_path):
    import imageio.v2 as imageio
    from fisxkit.render import render_outdir

    out = run_dir(tmp_path, dict(TWO, fixed=[1, 0]))  # the hot one is fixed: a heated wall

    def draw(field):
        job = render_outdir(out, {"field": field, "range": [300.0, 400.0], "size": [240, 160],
                                  "background": (0.0, 0.0, 0.0), "camera": CAMERA, "fixed_opacity": 1.0})
        x, y = job.renderer.project([[-1.0, 0.0, 0.3]]).round().astype(int)[0]
        return imageio.imread(out / "render" / "frame_00000.png")[y, x].astype(int), job.renderer

    hot, r = draw("temperature")
    assert np.abs(hot - r.colour(400.0)).max() <= 6  # its temperature's colour, not grey
    grey, r = draw("speed")  # a fixed particle has no speed of its own: grey
    assert abs(grey[0] - grey[2]) <= 12 and np.abs(grey - r.colour(0.0)).max() > 40


def test_during_a_run_the_range_widens_to_later_frames(has_gl, tmp_path):
    import imageio.v2 as imageio
    from fisxkit.render import Job
    from fisxkit.render.options import defaults

    out = run_dir(tmp_path, TWO, dict(points=TWO["points"], temperature=[500.0, 300.0]))
    opts = defaults() | {"field": "temperature", "size": [240, 160], "background": (0.0, 0.0, 0.0), "camera": CAMERA}
    job = Job(out, opts, span=(0, 1), grow=True)
    job.frame(out / "frames" / "frame_00000.vtp")
    assert job.range == (300.0, 400.0)
    png = job.frame(out / "frames" / "frame_00001.vtp")
    assert job.range == (300.0, 500.0) and job.renderer.range == (300.0, 500.0)
    hot = job.renderer.project([[-1.0, 0.0, 0.3]]).round().astype(int)[0]
    assert np.abs(imageio.imread(png)[hot[1], hot[0]].astype(int) - job.renderer.colour(500.0)).max() <= 6
