"""The documentation builds, and the Python session in docs/api.md runs as written."""
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_api_pages_session_runs(tmp_path, monkeypatch, capsys):
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "docs" / "api.md").read_text(), re.S)
    assert len(blocks) >= 5
    monkeypatch.chdir(tmp_path)  # the session writes out/rain here
    namespace = {}
    for block in blocks:
        exec(compile(block, "docs/api.md", "exec"), namespace)
    out = capsys.readouterr().out
    assert "(0.0, 0.0, -9.81)" in out
    assert "<mapping>: dynamics/gravity: key 'g': expected a list of three numbers [x, y, z] (m/s^2), got a text 'down'" in out
    assert "21 diagnostics rows" in out
    assert "already at frame 20 of 20; nothing to do" in out
    assert (tmp_path / "out" / "rain" / "frames" / "frame_00020.vtp").exists()


def test_the_docs_build_strict_with_the_api_reference(tmp_path):
    r = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-d", str(tmp_path / "site")],
                       cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    page = (tmp_path / "site" / "api" / "index.html").read_text()
    for name in ("set_params", "add_callback", "prepare_kernels", "load_scene"):
        assert f'id="fisxkit.simulation.Simulation.{name}"' in page or f'id="fisxkit.{name}"' in page, name


def test_no_file_of_the_project_points_outside_the_repository():
    """A user has the repository and nothing else: no document or code cites a file beside it."""
    tracked = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    pattern = re.compile(r"\.\./shared|(?<![\w.])shared/(seed|bench|PHYSICS|ARCHITECTURE|ENVIRONMENT|SCOPES)|/work/")
    hits = [f"{name}:{n}" for name in tracked if name.endswith((".py", ".md", ".yaml", ".yml", ".toml", ".txt"))
            and name != "tests/test_docs_examples.py"
            for n, line in enumerate((ROOT / name).read_text(errors="replace").splitlines(), 1) if pattern.search(line)]
    assert hits == []
