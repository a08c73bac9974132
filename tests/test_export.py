"""fisxkit export OUTDIR --format gsd: the frames as a GSD trajectory, read back with gsd.hoomd."""
import sys
from pathlib import Path

import numpy as np
import pytest

import fisxkit
from fisxkit.cli import main
from fisxkit.output.vtp import write_vtp
from fisxkit.render.frame import read
from fisxkit.runner import Runner
from fisxkit.state import State

gsd_hoomd = pytest.importorskip("gsd.hoomd")
ROOT = Path(__file__).resolve().parents[1]
NAMES = {"material_names": ["m"], "node_paths": ["/a"]}


@pytest.fixture(scope="module")
def jelly_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("jelly")
    sim = fisxkit.load_scene(ROOT / "scenes" / "jelly.yaml")
    runner = Runner(sim, out)
    runner.prepare()
    runner.run(2)
    return out, sim


def test_the_gsd_file_holds_every_frame(jelly_run, tmp_path, capsys):
    out, sim = jelly_run
    target = tmp_path / "jelly.gsd"
    assert main(["export", str(out), "--format", "gsd", "-o", str(target)]) == 0
    binders = len(sim.state.tables["binders"]["a"])
    assert capsys.readouterr().out == (f"wrote {target}: 3 frames of 472 particles and {binders} bonds; "
                                       "types jelly, stone\n")
    with gsd_hoomd.open(str(target), "r") as trajectory:
        assert len(trajectory) == 3
        for k, g in enumerate(trajectory):
            frame = read(out / "frames" / f"frame_{k:05d}.vtp")
            assert g.configuration.step == 100 * k  # 0.02 s frames of 2e-4 s steps
            assert g.particles.N == 472 and g.particles.types == ["jelly", "stone"]
            np.testing.assert_array_equal(g.particles.position, frame.points.astype(np.float32))
            np.testing.assert_array_equal(g.particles.velocity, frame.arrays["velocity"].astype(np.float32))
            np.testing.assert_array_equal(g.particles.mass, frame.arrays["mass"].astype(np.float32))
            np.testing.assert_array_equal(g.particles.diameter, (2 * frame.arrays["radius"]).astype(np.float32))
            np.testing.assert_array_equal(g.particles.typeid, frame.arrays["material"])
            assert g.bonds.N == binders and g.bonds.types == ["binder"]
            np.testing.assert_array_equal(g.bonds.group, frame.binders)
            box = np.asarray(g.configuration.box)
            assert box[3:].tolist() == [0, 0, 0]
            reach = (np.abs(frame.points) + frame.arrays["radius"][:, None]).max(axis=0)
            np.testing.assert_allclose(box[:3], 2 * reach, rtol=1e-7)
            assert np.all(np.abs(g.particles.position) < box[:3] / 2)  # HOOMD's box [-L/2, L/2) holds them
        np.testing.assert_array_equal(trajectory[2].particles.position, sim.positions.astype(np.float32))
        np.testing.assert_array_equal(trajectory[0].particles.typeid[:3], [1, 1, 1])  # the bed first: stone


def test_the_default_file_is_in_the_output_folder(tmp_path, capsys):
    """An emitter's run: no particles at first, then some (with a binder)."""
    (tmp_path / "frames").mkdir()
    write_vtp(tmp_path / "frames" / "frame_00000.vtp", State(0), names=NAMES)
    later = State(3)
    later.arrays["position"][:] = [[1.0, 0, 0], [0, -2.0, 0], [0, 0, 0.5]]
    later.arrays["radius"][:] = 0.25
    later.step = 40
    write_vtp(tmp_path / "frames" / "frame_00010.vtp", later, binders=[[0, 2]], names=NAMES)
    assert main(["export", str(tmp_path)]) == 0
    assert capsys.readouterr().out == (f"wrote {tmp_path / 'trajectory.gsd'}: 2 frames of 0 to 3 particles and "
                                       "0 to 1 bonds; types m\n")
    with gsd_hoomd.open(str(tmp_path / "trajectory.gsd"), "r") as trajectory:
        assert trajectory[0].particles.N == 0 and list(trajectory[0].configuration.box) == [1, 1, 1, 0, 0, 0]
        assert trajectory[1].particles.N == 3 and list(trajectory[1].configuration.box) == [2.5, 4.5, 1.5, 0, 0, 0]
        assert trajectory[1].configuration.step == 40 and trajectory[1].bonds.group.tolist() == [[0, 2]]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frames", "trajectory.gsd"]  # no temporary file left


def test_bad_folders_are_refused_with_one_line(tmp_path, capsys):
    assert main(["export", str(tmp_path / "none")]) == 2
    assert capsys.readouterr().err == f"error: no such output folder: {tmp_path / 'none'}\n"
    assert main(["export", str(tmp_path)]) == 2
    assert capsys.readouterr().err == (f"error: {tmp_path} has no frames (frames/frame_NNNNN.vtp); "
                                       "run a scene into it first\n")
    (tmp_path / "frames").mkdir()
    write_vtp(tmp_path / "frames" / "frame_00000.vtp", State(2))  # no names: as an older fisxkit wrote
    assert main(["export", str(tmp_path)]) == 2
    assert capsys.readouterr().err == (f"error: {tmp_path / 'frames' / 'frame_00000.vtp'}: no 'material_names' "
                                       "field data (written by an older fisxkit); run the scene again\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frames"]  # nothing written, no temporary file left
    assert main(["export", str(tmp_path), "-o", str(tmp_path / "no" / "t.gsd")]) == 2
    assert capsys.readouterr().err == f"error: -o {tmp_path / 'no' / 't.gsd'}: no such folder: {tmp_path / 'no'}\n"
    with pytest.raises(SystemExit) as exc:
        main(["export", str(tmp_path), "--format", "h5md"])
    assert exc.value.code == 2
    assert "fisxkit export: error: argument --format: invalid choice: 'h5md'" in capsys.readouterr().err


def test_without_gsd_the_message_names_the_extra(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "gsd", None)
    monkeypatch.setitem(sys.modules, "gsd.hoomd", None)
    assert main(["export", str(tmp_path)]) == 2
    assert capsys.readouterr().err == ("error: fisxkit export --format gsd needs the gsd package: "
                                       "pip install 'fisxkit[export]'\n")
