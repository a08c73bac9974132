"""Run output: ParaView files readable by VTK, diagnostics, checkpoint and exact resume."""
import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import fisxkit
from fisxkit.runner import Runner

ROOT = Path(__file__).resolve().parents[1]
JELLY = ROOT / "scenes" / "jelly.yaml"


def run_jelly(out, frames, resume=False):
    sim = fisxkit.load_scene(JELLY)
    runner = Runner(sim, out)
    runner.prepare(resume=resume)
    runner.run(frames)
    return sim


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    out = tmp_path_factory.mktemp("straight")
    return out, run_jelly(out, 6)


def test_resume_equals_uninterrupted(straight, tmp_path):
    out, full = straight
    run_jelly(tmp_path, 3)
    resumed = run_jelly(tmp_path, 6, resume=True)
    for name, arr in full.state.arrays.items():
        np.testing.assert_array_equal(resumed.state.arrays[name], arr, err_msg=name)
    assert resumed.state.step == full.state.step and resumed.state.time == full.state.time
    rows = list(csv.reader(open(tmp_path / "diagnostics.csv")))
    assert [r[0] for r in rows[1:]] == [str(k) for k in range(7)]


def test_cli_resume(tmp_path):
    cmd = [sys.executable, "-m", "fisxkit", "run", str(JELLY), "--out", str(tmp_path)]
    assert subprocess.run(cmd + ["--frames", "2"], capture_output=True).returncode == 0
    r = subprocess.run(cmd + ["--frames", "3", "--resume"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    meta, arrays, tables = fisxkit.load_state(tmp_path / "checkpoint.npz")
    assert meta["frame"] == 3 and len(tables["binders"]["a"]) > 0


def test_vtp_frames_read_back_with_vtk(straight):
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader
    out, sim = straight
    reader = vtkXMLPolyDataReader()
    reader.SetFileName(str(out / "frames" / "frame_00006.vtp"))
    reader.Update()
    poly = reader.GetOutput()
    assert poly.GetNumberOfPoints() == sim.state.n
    np.testing.assert_array_equal(vtk_to_numpy(poly.GetPoints().GetData()), sim.positions)
    pd = poly.GetPointData()
    for name in ("velocity", "radius", "mass", "id", "fixed", "material", "node", "force"):
        assert pd.GetArray(name) is not None, name
    np.testing.assert_array_equal(vtk_to_numpy(pd.GetArray("id")), sim.state.id)
    np.testing.assert_array_equal(vtk_to_numpy(pd.GetArray("velocity")), sim.velocities)
    assert poly.GetNumberOfLines() == len(sim.state.tables["binders"]["a"])
    assert poly.GetNumberOfVerts() == sim.state.n


def test_series_and_diagnostics(straight):
    out, sim = straight
    pvd = (out / "series.pvd").read_text()
    assert pvd.count("<DataSet") == 7 and 'file="frames/frame_00006.vtp"' in pvd
    rows = list(csv.DictReader(open(out / "diagnostics.csv")))
    assert len(rows) == 7
    assert set(rows[0]) >= {"frame", "time", "wall_s", "steps", "dt_min", "dt_max", "particles", "kinetic_energy",
                            "pe_binders", "pe_gravity", "momentum_x", "momentum_y", "momentum_z", "max_speed"}
    last = rows[-1]
    assert float(last["time"]) == pytest.approx(6 * 0.02, rel=1e-15)  # frames end exactly
    assert int(last["steps"]) == 100  # 0.02 s / 2e-4 s
    assert float(last["kinetic_energy"]) == pytest.approx(sim.kinetic_energy(), rel=1e-12)
    record = json.loads((out / "run.json").read_text())
    assert record["status"] == "completed" and record["totals"]["frames"] == 6
    assert {p["name"] for p in record["plugins"]} == {"repulsion", "binders", "gravity"}
    assert record["dependencies"]["numba"]
