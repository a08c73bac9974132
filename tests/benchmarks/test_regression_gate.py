"""The benchmark regression gate, run in CI in its short form: fisxkit's throughput on each
workload over the hand-written loop's (fisxkit/yardstick.py), measured in this run with the
passes alternated, must stay at or above 0.85 of the ratio in baseline.json (written by
``fisxkit bench --save``). Ratios, not times: a shared machine changes both sides alike.

Full form (every workload the baseline holds): ``fisxkit bench --n 20 --steps 40 --repeat 7
--workload fluid-box fluid fluid-thermal fluid-container binders cylinders flood --compare
tests/benchmarks/baseline.json`` (docs/performance.md).
"""
import os
from pathlib import Path

import pytest

from fisxkit.bench import compare, key, measure, read_baseline

BASELINE = Path(__file__).with_name("baseline.json")
CASES = [("fluid-box", 20), ("fluid", 20)]


def test_throughput_ratios_hold_against_the_baseline():
    baseline = read_baseline(BASELINE)
    if baseline["cores"] != os.cpu_count():
        pytest.skip(f"the baseline was measured on {baseline['cores']} cores, this machine has {os.cpu_count()}")
    results = [measure(n, steps=40, repeat=7, workload=w) for w, n in CASES]
    lines = []
    assert compare(results, baseline, say=lines.append), "\n".join(lines)
    assert all(f"{w}/{n ** 3}" in baseline["ratios"] for w, n in CASES)  # the gate compared every case


def test_the_gate_fails_below_085_of_the_baseline():
    base = {"ratios": {"fluid-box/8000": 2.0}}
    said = []
    assert compare([{"workload": "fluid-box", "particles": 8000, "ratio": 1.71}], base, said.append)
    assert not compare([{"workload": "fluid-box", "particles": 8000, "ratio": 1.69}], base, said.append)
    assert said[-1].endswith("1.69      2.00     84%  REGRESSION")


def test_bench_compare_exits_1_on_a_regression_and_2_on_a_bad_baseline(tmp_path, capsys):
    from fisxkit.cli import main
    high = tmp_path / "high.json"
    high.write_text('{"ratios": {"fluid-box/125": 99.0}}')
    assert main(["bench", "--n", "5", "--steps", "2", "--repeat", "1", "--compare", str(high)]) == 1
    assert "fluid-box/125" in capsys.readouterr().out
    bad = tmp_path / "bad.json"
    bad.write_text('{"ratios": {"fluid-box/125": "fast"}}')
    assert main(["bench", "--n", "5", "--compare", str(bad)]) == 2
    assert f"{bad}: not a baseline" in capsys.readouterr().err


def test_a_float32_measurement_reads_float32_copies_and_has_its_own_baseline_name():
    wide, narrow = (measure(8, steps=2, repeat=1, warmup=1, precision=p, reference=False) for p in ("float64", "float32"))
    assert (key(wide), key(narrow)) == ("fluid-box/512", "fluid-box/512/float32")
    # the sorted copies of position, velocity, radius and inverse mass: 8 values a particle, 4 bytes fewer each
    assert wide["bytes_per_particle"] - narrow["bytes_per_particle"] == 8 * 4


def test_bench_writes_its_figures_as_the_performance_table(tmp_path):
    import json

    from fisxkit.bench import markdown
    from fisxkit.cli import main
    table, figures = tmp_path / "t.md", tmp_path / "r.json"
    assert main(["bench", "--n", "5", "6", "--steps", "2", "--repeat", "1", "--table", str(table),
                 "--json", str(figures)]) == 0
    header, rule, *rows = table.read_text().splitlines()
    docs = (Path(__file__).parents[2] / "docs" / "performance.md").read_text().splitlines()
    assert header in docs and docs[docs.index(header) + 1] == rule  # the docs' own table
    for row, r in zip(rows, json.loads(figures.read_text()), strict=True):
        assert row == (f"| fluid-box | {r['particles']:,} | {r['particle_steps_per_second'] / 1e6:.2f} | "
                       f"{r['reference_per_second'] / 1e6:.2f} | {r['ratio']:.2f}x | {r['mean_neighbours']:.1f} | "
                       f"{r['bytes_per_particle']:,.0f} |")
    # a float32 row is named so; a row measured without the hand loop (under mpiexec) has no ratio
    alone = {"workload": "flood", "particles": 11754, "precision": "float32", "particle_steps_per_second": 1.5e6,
             "mean_neighbours": 25.06, "bytes_per_particle": 1324.4}
    assert markdown([alone]).splitlines()[2] == "| flood (float32) | 11,754 | 1.50 | - | - | 25.1 | 1,324 |"
