"""The accuracy report: a work-precision table, plot and summary from a scene."""
import csv
from pathlib import Path

from fisxkit.report import accuracy

ROOT = Path(__file__).resolve().parents[1]


def test_accuracy_report_on_the_oscillator(tmp_path):
    rows = accuracy(ROOT / "scenes" / "oscillator.yaml", tmp_path, rungs=3, repeats=1, frames=3)
    assert len(rows) == 4 * 3 and all(r["status"] == "ok" for r in rows)
    for name in ("accuracy.csv", "accuracy.png", "accuracy.md"):
        assert (tmp_path / name).stat().st_size > 0
    verlet = [r for r in rows if r["integrator"] == "velocity-verlet" and r["step"] == "fixed"]
    euler = [r for r in rows if r["integrator"] == "semi-implicit-euler" and r["step"] == "fixed"]
    # halving dt divides the error by about 4 (second order) and 2 (first order)
    for a, b in zip(verlet, verlet[1:]):
        assert 3.0 < a["position_end"] / b["position_end"] < 5.0
    for a, b in zip(euler, euler[1:]):
        assert 1.6 < a["position_end"] / b["position_end"] < 2.5
    assert all(r["momentum_drift"] < 1e-12 for r in rows)  # no external force: momentum is kept
    table = list(csv.DictReader(open(tmp_path / "accuracy.csv")))
    assert len(table) == 12 and table[0]["integrator"] == "semi-implicit-euler"
    assert "| error at most | fastest setting |" in (tmp_path / "accuracy.md").read_text()
