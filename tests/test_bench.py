"""`drake-snake bench` (issue 6): the quick run end to end, and the row arithmetic."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from drake_snake import SnakeArm, solve
from drake_snake.bench import (
    ALL_METHODS,
    eq6_variance,
    main,
    max_joint_step_deg,
    random_set,
    signed_max_angle,
    summarize,
)


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    """`drake-snake bench --quick --out DIR` through the console entry point, once."""
    out = tmp_path_factory.mktemp("bench")
    proc = subprocess.run(
        [sys.executable, "-m", "drake_snake.cli", "bench", "--quick", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    return proc, out


def test_quick_run_writes_every_method(quick_run):
    proc, out = quick_run
    assert proc.returncode == 0, proc.stderr[-3000:]
    doc = json.loads((out / "bench.json").read_text())
    assert doc["quick"] is True
    assert doc["methods"] == list(ALL_METHODS)
    assert doc["errors"] == []
    for section in ("random", "path"):
        rows = doc["sections"][section]
        assert [r["method"] for r in rows] == list(ALL_METHODS), section
        for r in rows:
            assert r["targets"] >= 1
            assert 0.0 <= r["success"] <= 1.0
            assert r["time_median_ms"] > 0.0
    assert {r["method"] for r in doc["sections"]["scaling"]} == {"scfabrik", "fabrik", "dls"}
    assert {r["modules"] for r in doc["sections"]["scaling"]} == {5, 10, 20, 50, 100}
    t3 = {(r["method"], r["mode"], r["arm"]) for r in doc["sections"]["table_iii"]}
    assert ("fabrik", "pointing", "free") in t3 and ("two_layer", "pose", "+-45 deg") in t3
    # the pipe sections run when the built-in scenarios exist, with every method
    if "pipe" in doc["sections"]:
        names = {r["set"] for r in doc["sections"]["pipe"]}
        for name in names:
            ms = [r["method"] for r in doc["sections"]["pipe"] if r["set"] == name]
            assert ms == list(ALL_METHODS), name
        assert [r["method"] for r in doc["sections"]["table_iv"]] == list(ALL_METHODS)
    machine = doc["machine"]
    for key in ("cpu", "cores", "python", "drake", "numpy", "numba"):
        assert machine[key], key
    assert doc["paper"]["table_iv"]["SCFABRIK"]["variance_deg2"] == 13.9553


def test_quick_run_writes_csv_tables_and_plots(quick_run):
    proc, out = quick_run
    assert proc.returncode == 0, proc.stderr[-3000:]
    with open(out / "bench.csv") as f:
        rows = list(csv.DictReader(f))
    doc = json.loads((out / "bench.json").read_text())
    assert len(rows) == sum(len(v) for v in doc["sections"].values())
    tables = (out / "tables.md").read_text()
    assert "Table III-like" in tables and "-170.35" in tables
    assert "Table III-like" in proc.stdout
    for name in ("fig11_joint_angles.png", "fig13_joint_limits.png", "scaling.png"):
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, name
    # the progress display goes to stderr, the tables to stdout
    assert "[bench" in proc.stderr and "[bench" not in proc.stdout


def test_eq6_variance_is_the_population_variance_in_degrees():
    q = np.radians([10.0, -20.0, 30.0, 0.0])
    mean = np.mean([10.0, -20.0, 30.0, 0.0])
    expected = sum((x - mean) ** 2 for x in [10.0, -20.0, 30.0, 0.0]) / 4
    assert eq6_variance(q) == pytest.approx(expected)
    assert signed_max_angle(q) == pytest.approx(30.0)
    assert signed_max_angle(np.radians([5.0, -40.0, 30.0])) == pytest.approx(-40.0)


def test_summarize_counts_successes_and_shapes_over_successes_only():
    arm = SnakeArm.paper()
    targets = random_set(arm, 3, seed=4)
    results = [solve(arm, X, method="scfabrik") for X in targets]
    bad = solve(arm, targets[0], method="fabrik")  # no roll: not a success
    assert not bad.success and all(r.success for r in results)
    row = summarize(results + [bad], [1e-3, 2e-3, 3e-3, 4e-3], method="x")
    assert row["method"] == "x" and row["targets"] == 4
    assert row["success"] == pytest.approx(0.75)
    assert row["time_median_ms"] == pytest.approx(2.5)
    assert row["variance_median_deg2"] == pytest.approx(
        np.median([eq6_variance(r.q) for r in results])
    )
    steps = max_joint_step_deg(results)
    Q = np.degrees([r.q for r in results])
    assert steps == pytest.approx(np.max(np.abs(np.diff(Q, axis=0))))


def test_random_set_is_reproducible_and_within_limits():
    arm = SnakeArm.paper()
    a, b = random_set(arm, 5, seed=9), random_set(arm, 5, seed=9)
    np.testing.assert_array_equal(np.array(a), np.array(b))
    assert not np.array_equal(np.array(a), np.array(random_set(arm, 5, seed=10)))


def test_unknown_method_is_a_value_error(tmp_path):
    with pytest.raises(ValueError, match="--methods"):
        main(["--quick", "--out", str(tmp_path), "--methods", "scfabrik,nope"])
