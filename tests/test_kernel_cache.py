"""The kernel cache (fisxkit/cache.py): a planted or damaged cached kernel never runs, and a
cache folder other users can write is refused."""
import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import FALLING

from fisxkit import cache

SCENE = FALLING


def fisxkit(tmp_path, *args, **env):
    full = {**os.environ, "FISXKIT_CACHE_DIR": str(tmp_path / "cache"), **env}
    return subprocess.run([sys.executable, "-m", "fisxkit", *args], capture_output=True, text=True, cwd=tmp_path,
                          env=full, timeout=300)


@pytest.fixture
def kernel(tmp_path):
    """The scene file and the path of its cached kernel (after one run made it)."""
    (tmp_path / "falling.yaml").write_text(SCENE)
    r = fisxkit(tmp_path, "kernel", "falling.yaml")
    assert r.returncode == 0, r.stderr
    path = Path(r.stdout.splitlines()[0][2:])
    assert path.parent == tmp_path / "cache" / "kernels" and path.is_file()
    return tmp_path / "falling.yaml", path


@pytest.mark.parametrize("command", ["run", "kernel"])
def test_a_planted_kernel_never_runs(kernel, tmp_path, command):
    scene, path = kernel
    genuine = path.read_text()
    marker = tmp_path / "planted-code-ran"
    path.write_text(f"open({str(marker)!r}, 'w').write('x')\n" + genuine)  # runs if imported, works otherwise
    r = fisxkit(tmp_path, command, str(scene))
    assert r.returncode == 0, r.stderr
    assert not marker.exists()
    assert path.read_text() == genuine  # rewritten before numba looked at it
    assert "did not hold the source it should" in r.stderr


def test_a_truncated_kernel_is_regenerated(kernel, tmp_path):
    scene, path = kernel
    genuine = path.read_text()
    path.write_text(genuine[:len(genuine) // 3])
    r = fisxkit(tmp_path, "run", str(scene))
    assert r.returncode == 0, r.stderr
    assert path.read_text() == genuine and "Traceback" not in r.stderr


@pytest.mark.parametrize("which", ["root", "kernels", "pycache"])
@pytest.mark.parametrize("mode", [0o777, 0o770, 0o1777])
def test_a_folder_others_can_write_is_refused(tmp_path, monkeypatch, which, mode):
    monkeypatch.setenv("FISXKIT_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    folder = cache.kernel_folder()
    target = {"root": folder.parent, "kernels": folder, "pycache": folder / "__pycache__"}[which]
    target.chmod(mode)
    with pytest.raises(cache.CacheError, match=f"{target} is writable by other users"):
        cache.kernel_folder()
    target.chmod(0o700)
    assert cache.kernel_folder() == folder


def test_a_shared_numba_cache_is_refused(tmp_path, monkeypatch):
    monkeypatch.setenv("FISXKIT_CACHE_DIR", str(tmp_path / "cache"))
    shared = tmp_path / "numba"
    shared.mkdir()
    shared.chmod(0o777)
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(shared))
    with pytest.raises(cache.CacheError, match="numba cache folder .* NUMBA_CACHE_DIR"):
        cache.kernel_folder()


def test_the_cli_refuses_with_exit_2(kernel, tmp_path):
    scene, path = kernel
    path.parent.chmod(0o777)
    r = fisxkit(tmp_path, "run", str(scene))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert f"error: the kernel cache folder {path.parent} is writable by other users (mode 0777)" in r.stderr


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0, reason="needs root to give files away")
def test_files_and_folders_of_another_user_are_refused(tmp_path, monkeypatch):
    monkeypatch.setenv("FISXKIT_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    folder = cache.kernel_folder()
    planted = folder / "fused_0123.py"
    planted.write_text("raise SystemExit('planted')\n")
    os.chown(planted, 4321, 4321)
    with pytest.raises(cache.CacheError, match="belongs to uid 4321|belongs to user"):
        cache.write_verified(planted, "x = 1\n")
    assert planted.read_text() == "raise SystemExit('planted')\n"
    os.chown(folder, 4321, 4321)
    with pytest.raises(cache.CacheError, match="belongs to .*not to you"):
        cache.kernel_folder()


def test_source_runs_from_memory(tmp_path):
    path = tmp_path / "m.py"
    path.write_text("VALUE = 'from the file'\n")
    module = cache.import_source("fisxkit_test_memory_module", "VALUE = 'from memory'\n", path)
    assert module.VALUE == "from memory" and module.__file__ == str(path)
    del sys.modules["fisxkit_test_memory_module"]
