""".vtp frames as other tools read them: zlib-compressed appended data in VTK's block layout,
material and node names as field data, frame times as exact decimals."""
import csv
import re
import zlib
from pathlib import Path

import numpy as np
import pytest

import fisxkit
from fisxkit.output.vtp import BLOCK, write_vtp
from fisxkit.render.frame import read
from fisxkit.runner import Runner
from fisxkit.spec import FieldSpec
from fisxkit.state import State

ROOT = Path(__file__).resolve().parents[1]
JELLY = ROOT / "scenes" / "jelly.yaml"
NAMES = {"material_names": ["jelly", "stone"], "node_paths": ["/bed", "/jelly", "/jelly/top"]}


def vtk_read(path):
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader
    reader = vtkXMLPolyDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    assert reader.GetErrorCode() == 0
    return reader.GetOutput()


def vtk_arrays(poly) -> dict:
    """Every array VTK read, as NumPy arrays (strings as lists), by where it lives and its name."""
    from vtkmodules.util.numpy_support import vtk_to_numpy
    out = {"points": vtk_to_numpy(poly.GetPoints().GetData()) if poly.GetPoints() else None}
    for where, data in (("point", poly.GetPointData()), ("cell", poly.GetCellData()), ("field", poly.GetFieldData())):
        for i in range(data.GetNumberOfArrays()):
            a = data.GetAbstractArray(i)
            out[f"{where}/{a.GetName()}"] = ([a.GetValue(k) for k in range(a.GetNumberOfValues())]
                                             if a.GetDataTypeAsString() == "string" else vtk_to_numpy(a))
    for kind, cells in (("verts", poly.GetVerts()), ("lines", poly.GetLines()), ("polys", poly.GetPolys())):
        out[f"{kind}/connectivity"] = vtk_to_numpy(cells.GetConnectivityArray())
        out[f"{kind}/offsets"] = vtk_to_numpy(cells.GetOffsetsArray())
    return out


def geometry_state(n):
    """``n`` particles with random values in every field (a temperature too), a time and a step."""
    rng = np.random.default_rng(7)
    s = State(n, (FieldSpec("temperature", unit="K"),))
    for name in ("position", "velocity", "force", "mass", "radius", "temperature"):
        s.arrays[name][:] = rng.normal(size=s.arrays[name].shape)
    s.arrays["id"][:] = np.arange(n) * 3
    s.arrays["fixed"][:] = rng.random(n) < 0.3
    s.arrays["material"][:] = rng.integers(0, 2, n)
    s.arrays["node"][:] = rng.integers(0, 3, n)
    s.time, s.step = 0.35, 1234
    return s


def appended(path) -> bytes:
    data = Path(path).read_bytes()
    start = data.index(b'<AppendedData encoding="raw">\n_') + len(b'<AppendedData encoding="raw">\n_')
    return data[start:]


def array_offset(path, name) -> int:
    return int(re.search(rf'Name="{name}"[^>]*offset="(\d+)"', Path(path).read_text("latin-1")).group(1))


@pytest.mark.parametrize("n", [4096, 5, 0])
def test_a_compressed_frame_reads_back_bitwise_as_the_uncompressed_one(tmp_path, n):
    """4096 particles: the radius array is exactly one zlib block, the positions three (a last
    block size of 0); 0 particles: every array empty (no blocks)."""
    s = geometry_state(n)
    cells = {"binders": [[0, 1], [2, 3]], "cylinders": [[1, 4]], "faces": [[0, 2, 4], [1, 2, 3]]} if n else {}
    write_vtp(tmp_path / "z.vtp", s, names=NAMES, **cells)
    write_vtp(tmp_path / "raw.vtp", s, names=NAMES, compress=False, **cells)
    assert 'header_type="UInt64" compressor="vtkZLibDataCompressor">' in (tmp_path / "z.vtp").read_text("latin-1")
    assert "compressor" not in (tmp_path / "raw.vtp").read_text("latin-1")
    z, raw = vtk_arrays(vtk_read(tmp_path / "z.vtp")), vtk_arrays(vtk_read(tmp_path / "raw.vtp"))
    assert list(z) == list(raw)
    for key in raw:
        a, b = np.asarray(z[key]), np.asarray(raw[key])
        assert a.tobytes() == b.tobytes() and a.dtype == b.dtype and a.shape == b.shape, key
    assert z["points"].tobytes() == s.position.tobytes()
    for name in ("velocity", "force", "mass", "radius", "temperature", "id", "material", "node"):
        assert z[f"point/{name}"].tobytes() == s.arrays[name].tobytes(), name
    np.testing.assert_array_equal(z["point/fixed"], s.fixed)
    assert "point/inv_mass" not in z
    assert z["field/TimeValue"].tolist() == [0.35] and z["field/step"].tolist() == [1234]
    assert z["field/material_names"] == NAMES["material_names"] and z["field/node_paths"] == NAMES["node_paths"]
    if n:
        assert z["lines/connectivity"].tolist() == [0, 1, 2, 3, 1, 4] and z["lines/offsets"].tolist() == [0, 2, 4, 6]
        assert z["polys/connectivity"].tolist() == [0, 2, 4, 1, 2, 3] and z["polys/offsets"].tolist() == [0, 3, 6]
        assert z["cell/cell_kind"].tolist() == [0] * n + [1, 1, 2, 3, 3]


def test_the_appended_blocks_follow_vtks_zlib_layout(tmp_path):
    """Number of blocks, block size, last block's size (0: full), compressed sizes, then the
    zlib blocks, each inflating to its part of the little-endian array."""
    s = geometry_state(5000)
    write_vtp(tmp_path / "z.vtp", s)
    data = appended(tmp_path / "z.vtp")
    for name, values in (("radius", s.radius), ("velocity", s.velocity), ("fixed", s.fixed.astype(np.uint8))):
        at = array_offset(tmp_path / "z.vtp", name)
        count, block, last = np.frombuffer(data, "<u8", 3, at)
        raw = values.astype(values.dtype.newbyteorder("<")).tobytes()
        assert (count, block, last) == (-(-len(raw) // BLOCK), 32768, len(raw) % BLOCK), name
        sizes = np.frombuffer(data, "<u8", count, at + 24)
        start = at + 24 + 8 * int(count)
        blocks = [data[a:b] for a, b in zip(start + np.r_[0, np.cumsum(sizes)[:-1]], start + np.cumsum(sizes))]
        assert b"".join(zlib.decompress(b) for b in blocks) == raw, name
    at = array_offset(tmp_path / "z.vtp", "TimeValue")
    assert np.frombuffer(data, "<u8", 3, at).tolist() == [1, 32768, 8]


def test_uncompressed_appended_arrays_are_a_byte_count_then_the_bytes(tmp_path):
    s = geometry_state(10)
    write_vtp(tmp_path / "raw.vtp", s, names=NAMES, compress=False)
    data = appended(tmp_path / "raw.vtp")
    at = array_offset(tmp_path / "raw.vtp", "radius")
    assert np.frombuffer(data, "<u8", 1, at)[0] == 80 and data[at + 8:at + 88] == s.radius.tobytes()
    at = array_offset(tmp_path / "raw.vtp", "node_paths")
    assert data[at:at + 8 + 23] == np.uint64(23).tobytes() + b"/bed\0/jelly\0/jelly/top\0"


def test_compressed_jelly_frames_are_a_fifth_of_raw(tmp_path):
    """Measured over the 61 frames of scenes/jelly.yaml: 1.79 MB against 7.33 MB raw (0.24)."""
    sim = fisxkit.load_scene(JELLY)
    for _ in range(3):
        sim.advance_frame()
    runner = Runner(sim, tmp_path)
    runner.whole = sim.gathered()
    contents = runner._vtp_contents()
    assert contents["compress"] is True  # the default
    write_vtp(tmp_path / "z.vtp", runner.whole, **contents)
    write_vtp(tmp_path / "raw.vtp", runner.whole, **{**contents, "compress": False})
    ratio = (tmp_path / "z.vtp").stat().st_size / (tmp_path / "raw.vtp").stat().st_size
    assert ratio < 0.3  # measured 0.21 at frame 3
    np.testing.assert_array_equal(read(tmp_path / "z.vtp").points, sim.positions)


TINY = """
scene: {name: tiny}
time: {frames: 7, frame_time: 0.05}
integrator: {method: semi-implicit-euler, step: fixed, dt: 0.01}
materials: {m: {radius: 0.1, mass: 2.0}, n: {radius: 0.2, mass: 1.0}}
nodes:
  - {name: a, kind: particles, material: m, points: [[0, 0, 1]], velocities: [[0.5, 0, 0]]}
  - {name: b, kind: particles, material: n, points: [[1, 0, 1]]}
dynamics:
  gravity: {g: [0, 0, -9.81]}
"""
EXACT = ["0.0", "0.05", "0.1", "0.15", "0.2", "0.25", "0.3", "0.35"]


def run_tiny(tmp_path, frames, resume=False, output=""):
    (tmp_path / "tiny.yaml").write_text(TINY + output)
    sim = fisxkit.load_scene(tmp_path / "tiny.yaml")
    runner = Runner(sim, tmp_path / "out")
    runner.prepare(resume=resume)
    runner.run(frames)
    return sim, tmp_path / "out"


def test_frame_times_are_exact_decimals(tmp_path):
    sim, out = run_tiny(tmp_path, 7)
    assert 3 * 0.05 != 0.15 and sim.state.time == 7 * 0.05  # the simulation's own clock is left as it is
    assert re.findall(r'timestep="([^"]+)"', (out / "series.pvd").read_text()) == EXACT
    assert [row["time"] for row in csv.DictReader(open(out / "diagnostics.csv"))] == EXACT
    for k in (3, 7):
        poly = vtk_read(out / "frames" / f"frame_{k:05d}.vtp")
        assert poly.GetFieldData().GetArray("TimeValue").GetValue(0) == float(EXACT[k])
        assert read(out / "frames" / f"frame_{k:05d}.vtp").time == float(EXACT[k])
    assert vtk_arrays(vtk_read(out / "frames" / "frame_00007.vtp"))["field/step"].tolist() == [35]


def test_a_resumed_run_lists_the_same_exact_times(tmp_path):
    run_tiny(tmp_path, 3)
    _, out = run_tiny(tmp_path, 7, resume=True)
    assert re.findall(r'timestep="([^"]+)"', (out / "series.pvd").read_text()) == EXACT


def test_frames_name_their_materials_and_nodes(tmp_path):
    sim, out = run_tiny(tmp_path, 1)
    assert sim.model.material_names == ("m", "n") and sim.model.node_paths == ("/a", "/b")
    z = vtk_arrays(vtk_read(out / "frames" / "frame_00001.vtp"))
    assert z["field/material_names"] == ["m", "n"] and z["field/node_paths"] == ["/a", "/b"]
    assert z["point/material"].tolist() == [0, 1] and z["point/node"].tolist() == [0, 1]
    frame = read(out / "frames" / "frame_00001.vtp")
    assert frame.field_data["material_names"] == ("m", "n") and frame.field_data["node_paths"] == ("/a", "/b")


def test_output_compress_false_writes_raw_frames(tmp_path):
    _, out = run_tiny(tmp_path, 1, output="output: {compress: false}\n")
    text = (out / "frames" / "frame_00001.vtp").read_text("latin-1")
    assert "compressor" not in text and '<AppendedData encoding="raw">' in text
    assert read(out / "frames" / "frame_00001.vtp").field_data["node_paths"] == ("/a", "/b")


def test_output_compress_must_be_a_bool(tmp_path):
    from fisxkit.errors import SceneError
    (tmp_path / "tiny.yaml").write_text(TINY + "output: {compress: zlib}\n")
    with pytest.raises(SceneError) as err:
        fisxkit.load_scene(tmp_path / "tiny.yaml")
    assert [str(p) for p in err.value.problems] == [
        f"{tmp_path / 'tiny.yaml'}:11:10: output: key 'compress': expected true or false, got a text 'zlib'"]


def test_the_failure_frame_names_its_materials(tmp_path):
    bad = TINY.replace("dt: 0.01}", "dt: 0.01, max_move: 0.001}")
    (tmp_path / "tiny.yaml").write_text(bad)
    sim = fisxkit.load_scene(tmp_path / "tiny.yaml")
    runner = Runner(sim, tmp_path / "out")
    runner.prepare()
    with pytest.raises(fisxkit.errors.SimulationFailure):
        runner.run(7)
    z = vtk_arrays(vtk_read(tmp_path / "out" / "failure.vtp"))
    assert z["field/material_names"] == ["m", "n"] and z["field/node_paths"] == ["/a", "/b"]
