"""The command's help shows every default a user can rely on."""

from __future__ import annotations

import contextlib
import io
import re

import pytest

from drake_snake import cli


def _help(argv):
    out = io.StringIO()
    with contextlib.redirect_stdout(out), pytest.raises(SystemExit) as info:
        cli.main(argv)
    assert info.value.code == 0
    return re.sub(r"\s+", " ", out.getvalue())


def test_solve_help_shows_every_option_with_its_default():
    text = _help(["solve", "--help"])
    assert "which part of the pose to reach (default: pose)" in text
    assert "the IK method (default: scfabrik)" in text
    assert "(default: the mode's, position 200, pointing 300, pose 400)" in text
    assert "(default: (0.0, 0.0, 0.0))" in text
    assert "(default: None)" not in text


def test_the_documented_iteration_defaults_are_the_solvers():
    from drake_snake.solvers import DEFAULT_MAX_ITERATIONS

    text = _help(["solve", "--help"])
    for mode, n in DEFAULT_MAX_ITERATIONS.items():
        assert f"{mode} {n}" in text


def test_reach_help_shows_every_default():
    text = _help(["reach", "--help"])
    for shown in ("depths along the centerline (default: 100)",
                  "tool rolls over a turn (default: 72)",
                  "seed of the random restarts (default: 0)",
                  "(default: the scenario's controller.clearance_margin)",
                  "(default: ./out)"):  # fmt: skip
        assert shown in text, shown
    assert "(default: None)" not in text and "(default: False)" not in text


def test_bench_writes_under_out_by_default():
    from drake_snake.bench.command import DEFAULT_OUT, build_parser

    assert DEFAULT_OUT.parts == ("out", "bench")
    assert build_parser().parse_args([]).out == str(DEFAULT_OUT)
