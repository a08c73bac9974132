"""Files from outside (fisxkit/files.py, fisxkit/output/checkpoint.py): pipes and devices,
headers that claim more than the file holds, zip bombs, non-finite data, index tables and meta
of the wrong type are refused with the file named, before anything is allocated."""
import io
import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from fisxkit import memory, toolkit as tk
from fisxkit.errors import SceneError
from fisxkit.files import InputError
from fisxkit.output.checkpoint import read_checkpoint, restore
from fisxkit.scene.schema import load, validate
from fisxkit.simulation import from_text

TERRAIN = """\
scene: {name: t}
materials: {g: {radius: 0.05}}
nodes: [{name: ground, kind: terrain, material: g, size: [1, 1, 0], image: IMAGE}]
dynamics: {repulsion: {}}
"""
PAIR = """\
scene: {name: pair}
time: {frames: 2, frame_time: 0.01}
integrator: {dt: 0.005}
materials: {w: {radius: 0.05}}
nodes:
  - {name: p, kind: particles, material: w, points: [[0, 0, 0], [0.2, 0, 0], [0.4, 0, 0]],
     binders: {connect: pairs, pairs: [[0, 1], [1, 2]]}}
dynamics: {binders: {}, gravity: {}}
"""


def npy_header(shape, descr="<f8"):
    header = f"{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}"
    header += " " * (118 - len(header)) + "\n"
    return b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header.encode()


def terrain_problem(tmp_path, image):
    with pytest.raises(SceneError) as err:
        validate(TERRAIN.replace("IMAGE", str(image)), "t.yaml")
    text = str(err.value)
    assert "/ground: key 'image'" in text and "Traceback" not in text
    return text


def special_files(tmp_path):
    fifo = tmp_path / "fifo.png"
    os.mkfifo(fifo)
    return {"a named pipe": fifo, "a device": Path("/dev/zero"), "a folder": tmp_path}


@pytest.mark.parametrize("kind", ["a named pipe", "a device", "a folder"])
def test_only_regular_files_are_read(tmp_path, kind):
    path = special_files(tmp_path)[kind]
    assert f"is {kind}; expected a regular file" in terrain_problem(tmp_path, path)
    with pytest.raises(SceneError, match=f"the scene file is {kind}"):
        load(path)
    mesh = TERRAIN.replace("kind: terrain", "kind: mesh").replace("size: [1, 1, 0], image: IMAGE", f"file: {path}")
    with pytest.raises(SceneError, match=f"/ground: key 'file': .*mesh file is {kind}"):
        validate(mesh)
    with pytest.raises(tk.ToolkitError, match=f"is {kind}"):
        tk.load(path)


@pytest.mark.parametrize("content, message", [
    (npy_header("(1000000, 1000000)"), "claims shape (1000000, 1000000) of float64"),
    (npy_header("(3, 3)") + b"\0" * 10, "claims shape (3, 3) of float64 (72 bytes), but the file holds 10 bytes"),
    (npy_header("(2, 2)", "|O") + b"\0" * 32, "describes no plain numeric array"),
    (b"\x93NUMPY\x01\x00\x28\x00" + b"{" * 40, "header cannot be read"),
    (b"\x93NUMPY\x02\x00\xff\xff\xff\x7f" + b"{" * 40, "the .npy header claims 2147483647 bytes"),
    (b"just text", "not a .npy array"),
])
def test_npy_headers_are_checked_before_allocating(tmp_path, content, message):
    (tmp_path / "h.npy").write_bytes(content)
    assert message in terrain_problem(tmp_path, tmp_path / "h.npy")


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_heights_are_refused(tmp_path, bad):
    z = np.ones((4, 4))
    z[2, 1] = bad
    np.save(tmp_path / "h.npy", z)
    assert "holds non-finite heights" in terrain_problem(tmp_path, tmp_path / "h.npy")


@pytest.mark.parametrize("content, message", [
    (b"GIF89a not a png", "not a PNG image"),
    (b"\x89PNG\r\n\x1a\n" + b"\0\0\0\x0dIHDR" + (100000).to_bytes(4, "big") * 2 + b"\x08\0\0\0\0",
     "a PNG of 100000 x 100000 pixels"),
    (b"\x89PNG\r\n\x1a\n" + b"\0\0\0\x0dIHDR" + (4).to_bytes(4, "big") * 2 + b"\x08\0\0\0\0garbage",
     "cannot read the height image"),
])
def test_png_images_are_checked(tmp_path, content, message):
    (tmp_path / "h.png").write_bytes(content)
    assert message in terrain_problem(tmp_path, tmp_path / "h.png")


def test_a_good_height_image_still_reads(tmp_path):
    np.save(tmp_path / "h.npy", np.arange(16.0).reshape(4, 4))
    validate(TERRAIN.replace("IMAGE", str(tmp_path / "h.npy")))


# -- checkpoints and state files -------------------------------------------------------

@pytest.fixture
def checkpoint(tmp_path):
    sim = from_text(PAIR, str(tmp_path / "pair.yaml"))
    sim.run(1)
    sim.save(tmp_path / "checkpoint.npz")
    return tmp_path / "checkpoint.npz"


def rewrite(path, meta=None, arrays=None, tables=None):
    """The checkpoint at ``path`` with parts of its meta, arrays or tables replaced."""
    m, a, t = read_checkpoint(path)
    m.update(meta or {})
    a.update(arrays or {})
    for (table, col), v in (tables or {}).items():
        t[table][col] = v
    entries = {f"state/{k}": v for k, v in a.items()}
    entries.update({f"table/{tb}/{c}": v for tb, cols in t.items() for c, v in cols.items()})
    np.savez(path, meta=np.array(json.dumps(m)), **entries)


def resume_problem(path):
    sim = from_text(PAIR, str(path.parent / "pair.yaml"))
    with pytest.raises(InputError) as err:
        restore(sim, path)
    return str(err.value)


@pytest.mark.parametrize("meta, message", [
    ({"time": "0.01"}, "its time is not a number >= 0"),
    ({"time": -0.01}, "its time is not a number >= 0"),
    ({"frame": -1, "time": -0.01}, "its time is not a number"),
    ({"frame": -1}, "its frame is not a whole number >= 0"),
    ({"frame": 1.5}, "its frame is not a whole number"),
    ({"step": True}, "its step is not a whole number"),
    ({"next_id": "3"}, "its next_id is not a whole number"),
    ({"ledger": [1, 2]}, "its ledger is not a mapping of counts"),
    ({"ledger": {"emitted": "many"}}, "its ledger is not a mapping of counts"),
    ({"controllers": "x"}, "other controllers"),
    ({"backend": [1]}, "its backend state is not a mapping"),
    ({"backend": {"skin": {"rung": "thin"}}}, "its backend state cannot be read (not a skin tuning"),
    ({"format": 0}, "its format is 0, and this fisxkit reads format 1"),
    ({"frame": 7}, "is not the end of its frame 7"),
    ({"next_id": 2}, "ids are not unique, or not below its next_id"),
])
def test_checkpoint_meta_is_checked_on_resume(checkpoint, meta, message):
    rewrite(checkpoint, meta=meta)
    assert message in resume_problem(checkpoint)


@pytest.mark.parametrize("column, values, message", [
    (("binders", "a"), [0, -3], "column 'a' names particles outside 0 to 2"),
    (("binders", "b"), [1, 3], "column 'b' names particles outside 0 to 2"),
    (("binders", "a"), [0.0, 1.0], "column 'a' names particles outside"),
])
def test_index_tables_are_checked(checkpoint, column, values, message):
    rewrite(checkpoint, tables={column: np.asarray(values)})
    assert message in resume_problem(checkpoint)
    with pytest.raises(tk.ToolkitError, match=message):
        tk.load(checkpoint)


@pytest.mark.parametrize("field, change, message", [
    ("position", lambda v: np.where(v == 0.2, np.nan, v), "field 'position' holds non-finite values"),
    ("id", lambda v: np.array([0, 1, 1]), "ids are not unique"),
    ("mass", lambda v: -v, "zero or negative mass"),
    ("material", lambda v: v + 5, "its material indices name materials the scene does not have"),
    ("node", lambda v: v - 1, "its node indices name nodes"),
])
def test_checkpoint_values_are_checked(checkpoint, field, change, message):
    _, a, _ = read_checkpoint(checkpoint)
    rewrite(checkpoint, arrays={field: change(a[field]).astype(a[field].dtype)})
    assert message in resume_problem(checkpoint)


def test_controller_state_that_cannot_be_read(tmp_path):
    scene = PAIR + "controllers: [{type: emitter, material: w, nx: 1, ny: 1, rate: 10, speed: 1, position: [0, 0, 2]}]\n"
    sim = from_text(scene, str(tmp_path / "e.yaml"))
    sim.run(1)
    sim.save(tmp_path / "c.npz")
    rewrite(tmp_path / "c.npz", meta={"controllers": ["not a state"]})
    with pytest.raises(InputError, match="the saved state of controller 0 cannot be read"):
        restore(from_text(scene, str(tmp_path / "e.yaml")), tmp_path / "c.npz")


def test_a_huge_header_in_a_small_archive(tmp_path):
    """678 bytes that claim 7 TiB: refused from the header, nothing allocated."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        z.writestr("meta.npy", npy_header("()", "<U2") + "{}".encode("utf-32-le"))
        z.writestr("state/position.npy", npy_header("(1000000000000, 1)"))
    (tmp_path / "bomb.npz").write_bytes(buf.getvalue())
    assert len(buf.getvalue()) < 1000
    with pytest.raises(tk.ToolkitError, match="claims shape \\(1000000000000, 1\\) of float64"):
        tk.load(tmp_path / "bomb.npz")


def test_a_zip_bomb_is_refused_from_its_directory(tmp_path, monkeypatch):
    """Members whose declared sizes exceed the memory available are never decompressed."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("meta.npy", npy_header("()", "<U2") + "{}".encode("utf-32-le"))
        z.writestr("state/position.npy", npy_header("(1000000, 3)") + bytes(24_000_000))
    (tmp_path / "bomb.npz").write_bytes(buf.getvalue())
    assert len(buf.getvalue()) < 100_000
    monkeypatch.setattr(memory, "available", lambda: 10_000_000)
    with pytest.raises(tk.ToolkitError, match="unpacks to 22.9 MiB, more than the 9.54 MiB allowed"):
        tk.load(tmp_path / "bomb.npz")


def test_archives_of_other_things(tmp_path):
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        z.writestr("meta.npy", npy_header("()", "<U2") + "{}".encode("utf-32-le"))
        z.writestr("readme.txt", "hello")
    (tmp_path / "x.npz").write_bytes(buf.getvalue())
    with pytest.raises(tk.ToolkitError, match="'readme.txt', which is no numpy array"):
        tk.load(tmp_path / "x.npz")


def test_cli_state_info_refuses_without_a_traceback(tmp_path):
    (tmp_path / "bomb.npz").write_bytes(b"PK\x05\x06" + b"\0" * 18)  # an empty zip
    os.mkfifo(tmp_path / "pipe.npz")
    for name, message in (("bomb.npz", "no 'meta' entry"), ("pipe.npz", "is a named pipe")):
        r = subprocess.run([sys.executable, "-m", "fisxkit", "state", "info", name], cwd=tmp_path,
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 2 and message in r.stderr and "Traceback" not in r.stderr


def test_resume_of_a_crafted_checkpoint_exits_2(tmp_path):
    (tmp_path / "pair.yaml").write_text(PAIR)
    r = subprocess.run([sys.executable, "-m", "fisxkit", "run", "pair.yaml", "--out", "o"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    rewrite(tmp_path / "o" / "checkpoint.npz", meta={"frame": -1, "time": -0.01})
    r = subprocess.run([sys.executable, "-m", "fisxkit", "run", "pair.yaml", "--out", "o", "--resume"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and "its time is not a number >= 0" in r.stderr and "Traceback" not in r.stderr
    assert not list((tmp_path / "o" / "frames").glob("frame_-*"))
