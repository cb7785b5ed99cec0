"""The mutation harness (tools/mutants.py) against the tree: every snippet still applies
once and compiles, and its dependency analysis sends a mutation to the kernels that
can see it (across files) and nowhere else. Runs no mutant (``make mutants`` does)."""

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def mutants():
    spec = importlib.util.spec_from_file_location("mutants_tool", ROOT / "tools" / "mutants.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up by name
    spec.loader.exec_module(mod)
    yield mod
    del sys.modules[spec.name]


@pytest.fixture(scope="module")
def graph(mutants):
    return mutants.DependencyGraph(ROOT)


def test_every_snippet_applies_once(mutants):
    mutants.check(mutants.MUTANTS, ROOT)  # a SystemExit naming the stale ones otherwise
    assert len(mutants.MUTANTS) >= 40


def _reached(mutants, graph, name):
    m = next(m for m in mutants.MUTANTS if m.name == name)
    seeds = mutants.mutated_definitions(graph, ROOT, m)
    return {f"{mod}.{n}" for mod, n in graph.affected(seeds) & graph.kernels}


def test_a_kernel_mutation_reaches_its_callers_in_other_files(mutants, graph):
    # limits.py's clamp is called by the reaching passes, which scfabrik.py calls
    reached = _reached(mutants, graph, "reverse-yaw-sign")
    assert {
        "solvers.limits.clamp_joint_reverse",
        "solvers.reaching.forward_reach",
        "solvers.scfabrik.scfabrik",
        "solvers.scfabrik.scfabrik_free",
    } <= reached
    assert "arm.link_frames_into" not in reached
    assert "pipe_clearance.segment_max_distances" not in reached


def test_a_mutated_constant_reaches_the_kernels_that_read_it(mutants, graph):
    seeds = {("solvers.scfabrik", "CLEARANCE_SLACK")}
    reached = {f"{m}.{n}" for m, n in graph.affected(seeds) & graph.kernels}
    assert {"solvers.scfabrik.decide_status", "solvers.scfabrik.scfabrik"} <= reached


def test_a_python_mutation_reaches_no_kernel(mutants, graph):
    assert _reached(mutants, graph, "within-limits-or") == set()
    assert _reached(mutants, graph, "finish-unreachable-2x") == set()


def test_cache_files_map_to_their_definitions(mutants, graph):
    line = graph.defs[("solvers.limits", "clamp_joint_reverse")][0]
    name = f"limits.clamp_joint_reverse-solvers.limits.{line}.py311.nbi"
    assert mutants.cache_entry_key(graph, name) == ("solvers.limits", "clamp_joint_reverse")
    assert mutants.cache_entry_key(graph, "other.f-elsewhere.3.py311.nbi") is None
