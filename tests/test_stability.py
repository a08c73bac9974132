"""The quick torture subset: stiff, symmetric and degenerate cases stay finite or fail cleanly."""
import pytest

from fisxkit import stability


@pytest.mark.parametrize("method", ["semi-implicit-euler", "velocity-verlet"])
def test_stiff_binder_past_the_symplectic_limit_fails_cleanly_with_fixed_steps(method):
    outcome, detail = stability.run_case(stability.binder_pair(method, "fixed", 0.05))  # omega dt = 0.32
    assert outcome == "stable" and abs(detail["energy_ratio"] - 1) < 0.2
    outcome, detail = stability.run_case(stability.binder_pair(method, "fixed", 8.0))
    assert outcome == "failed cleanly"
    assert "would move a particle" in detail["message"] and "particle ids 0, 1" in detail["message"]
    assert "dynamic 'binders'" in detail["message"]


def test_cfl_survives_the_stiff_binder():
    outcome, detail = stability.run_case(stability.binder_pair("semi-implicit-euler", "cfl", 8.0))
    assert outcome == "stable"


def test_dense_symmetric_lattice_does_not_resonate():
    outcome, detail = stability.run_case(stability.lattice("semi-implicit-euler", "fixed", None))
    assert outcome == "stable" and detail["energy_drift_per_s"] < 0.1


def test_degenerate_input_stays_finite():
    """Coincident particles, points on a face plane and edge, a zero-area face, a zero-length
    cylinder, radii 1e-4 to 10 and temperatures 1e-3 to 1e6 K: finite, no crash."""
    outcome, detail = stability.run_case(stability.degenerate("semi-implicit-euler", "fixed", None))
    assert outcome == "stable", detail.get("message")


def test_a_planted_instability_is_reported_with_the_right_particle_ids():
    text = stability.binder_pair("semi-implicit-euler", "fixed", 0.5).replace(
        "points: [[0, 0, 0], [1, 0, 0]]", "points: [[0, 0, 0], [1, 0, 0], [5, 5, 5], [6, 5, 5]], "
        "masses: [1.0, 1.0, 1.0e-6, 1.0e-6]").replace("pairs: [[0, 1]]", "pairs: [[0, 1], [2, 3]]")
    outcome, detail = stability.run_case(text)
    assert outcome == "failed cleanly"
    assert "particle ids 2, 3;" in detail["message"] or "particle ids 3, 2;" in detail["message"]


def test_the_suite_reports_each_case_as_it_ends(monkeypatch, capsys):
    from fisxkit import stability
    monkeypatch.setattr(stability, "CASES", stability.CASES[:1])  # the stiff binder, 3 settings when quick
    rows = stability.suite(quick=True)
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == len(rows) == 9
    assert lines[0].startswith("stability [1/9] stiff binder, semi-implicit-euler, fixed k dt^2 / mu = 0.5: stable (")
    assert [line.split(": ")[1].split(" (")[0] for line in lines] == [r["outcome"] for r in rows]
