"""README.md cannot rot: its snippets run, its scenario loads and runs, its links resolve."""

from __future__ import annotations

import importlib.util
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
PICTURE = "docs/images/demo.png"
BENCH_PAGE = ROOT / "docs" / "bench" / "README.md"
#: the built-in scenario file that the README's HardwareStation section shows
SHARED = ROOT / "diagrams" / "hardware_station.yaml"

_FENCE = re.compile(r"^```(\w*)\n(.*?)^```\s*$", re.S | re.M)

#: Run in a subprocess: every ```python block in order, in one namespace (later blocks
#: use what earlier ones defined), each compiled under its own name for tracebacks.
RUNNER = """\
import json
import sys
import warnings

from pydrake.common.deprecation import DrakeDeprecationWarning

warnings.simplefilter("error", DrakeDeprecationWarning)
namespace = {"__name__": "__main__"}
for i, block in enumerate(json.loads(sys.stdin.read())):
    exec(compile(block, f"README.md python block {i + 1}", "exec"), namespace)
    print(f"block {i + 1} ok", flush=True)
"""


def readme_text():
    return README.read_text(encoding="utf-8")


def code_blocks(text, language):
    return [body for lang, body in _FENCE.findall(text) if lang == language]


def sections(text):
    """(heading, body) of every level-2 section, in order."""
    parts = re.split(r"^## +(.+?)\s*$", text, flags=re.M)
    return list(zip(parts[1::2], parts[2::2], strict=True))


def _slug(heading):
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    s = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return s.replace(" ", "-")


def test_quick_start_is_the_first_section_with_the_two_commands():
    first_heading, body = sections(readme_text())[0]
    assert first_heading == "Quick start"
    blocks = _FENCE.findall(body)
    assert [(lang, code.strip()) for lang, code in blocks] == [("sh", "make demo\nmake test")]


def test_the_picture_is_committed_and_shows_the_arm():
    text = readme_text()
    assert re.search(r"!\[[^\]]+\]\(" + re.escape(PICTURE) + r"\)", text)
    path = ROOT / PICTURE
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the same check as the browser test: the arm's colours are in the picture
    spec = importlib.util.spec_from_file_location("_browser", ROOT / "tests" / "test_browser.py")
    browser = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(browser)
    import matplotlib.image

    counts = browser.colour_pixel_counts(matplotlib.image.imread(path), browser.arm_colours())
    assert min(counts) >= browser.MIN_PIXELS, counts


@pytest.mark.parametrize("page", [README, BENCH_PAGE], ids=["README", "docs/bench"])
def test_local_links_and_anchors_resolve(page):
    text = page.read_text(encoding="utf-8")
    anchors = {_slug(h) for h in re.findall(r"^#+ +(.+?)\s*$", text, flags=re.M)}
    links = re.findall(r"\]\(([^)\s]+)\)", text)
    assert links
    for link in links:
        if re.match(r"[a-z]+://", link):
            continue
        if link.startswith("#"):
            assert link[1:] in anchors, f"no heading for the link {link}"
        else:
            target = page.parent / link.split("#")[0]
            assert target.exists(), f"{page.name}: the link {link} points nowhere"


def test_the_readme_is_the_front_door_and_the_tables_live_in_docs_bench():
    text = readme_text()
    # the benchmark tables moved out: the README links them and keeps the headline only
    assert "docs/bench/README.md" in text
    assert len([line for line in text.splitlines() if line.startswith("|")]) < 20
    bench = BENCH_PAGE.read_text(encoding="utf-8")
    assert "SCFABRIK against Drake IK + SNOPT" in bench and bench.count("\n|") > 100
    # the API reference and how the first run compiles
    assert "make docs" in text
    quick = dict(sections(text))["Quick start"]
    assert "compiling the" in quick and "compiled" in quick and "chromium" in quick


def test_python_snippets_run(tmp_path):
    blocks = code_blocks(readme_text(), "python")
    # solve, track, the controller in a diagram, the station, the unit test of the
    # block, its closed loop, the HardwareStation
    assert len(blocks) >= 7
    env = dict(os.environ, DRAKE_SNAKE_TEST="1", _DRAKE_DEPRECATION_IS_ERROR="1")
    env["MPLBACKEND"] = "Agg"
    proc = subprocess.run(
        [sys.executable, "-c", RUNNER],
        input=json.dumps(blocks),
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stderr[-6000:]
    assert f"block {len(blocks)} ok" in proc.stdout


@pytest.fixture(scope="module")
def readme_scenarios(tmp_path_factory):
    from drake_snake.scenario import load_scenario

    blocks = code_blocks(readme_text(), "yaml")
    assert blocks, "the README shows the scenario format"
    tmp = tmp_path_factory.mktemp("readme_yaml")
    loaded = []
    for i, block in enumerate(blocks):
        path = tmp / f"readme_{i}.yaml"
        path.write_text(block, encoding="utf-8")
        loaded.append(load_scenario(path))
    return loaded


def test_yaml_snippet_is_a_scenario_that_runs(readme_scenarios):
    from drake_snake.demo import run_scenario

    for scenario in readme_scenarios:
        duration = scenario.settle_time + 2 * scenario.segment_duration
        summary = run_scenario(scenario, duration=duration, meshcat=False, progress=False)
        assert summary["waypoints_measured"] == 3
        # the example is one that works: it tracks and keeps out of the wall
        assert summary["max_tool_position_error_m"] < 1e-3
        assert not summary["wall_penetration"]
        assert not summary["obstacle_penetration"]


def test_the_sections_users_look_for_are_there_with_code():
    found = dict(sections(readme_text()))
    hardware = "In a HardwareStation, from the same scenario file"
    for heading in ("Install", "Testing a diagram with the controller", hardware):
        assert heading in found, heading
    install = code_blocks(found["Install"], "sh")
    assert any("pip install ." in b for b in install)
    assert any("pip install dist/drake_snake-" in b for b in install)
    testing = "".join(code_blocks(found["Testing a diagram with the controller"], "python"))
    assert "EvalUniquePeriodicDiscreteUpdate" in testing and "tracking_step(" in testing
    (station,) = code_blocks(found[hardware], "python")
    assert "MakeHardwareStation" in station and "PipeCallback" in station
    assert "load_station_scenario" in station and "load_scenario" in station
    (shared,) = code_blocks(found[hardware], "yaml")
    assert "JointStiffnessDriver" in shared and "drake_snake:" in shared
    assert "add_weld" in shared and "rotation: !Rpy" in shared
    # a screen of recipe
    assert len(station.strip().splitlines()) <= 40


def test_the_shared_scenario_shown_is_the_built_in_file():
    (_, body) = [s for s in sections(readme_text()) if s[0].startswith("In a HardwareStation")][0]
    (shared,) = code_blocks(body, "yaml")
    assert shared.strip() in SHARED.read_text(encoding="utf-8")


def test_yaml_snippet_uses_drakes_config_structs(readme_scenarios):
    from drake_snake.station import MakeSnakeStation

    scenario = readme_scenarios[0]
    assert scenario.name == "my_curved_pipe"
    assert [d.add_model.name for d in scenario.directives if d.add_model] == ["post"]
    assert scenario.plant_config.time_step == 0.001
    assert scenario.visualization.publish_proximity
    # the post, added by directives, is in the plant, welded, and is an obstacle (its
    # collision geometry with the sphere's) to the controller and the measurements,
    # which query the station's query plant (the same models, the fine wall)
    station = MakeSnakeStation(scenario)
    for plant in (station.plant(), station.query_plant()):
        post = plant.GetModelInstanceByName("post")
        X_WP = plant.GetFrameByName("base", post).CalcPoseInWorld(plant.CreateDefaultContext())
        np.testing.assert_allclose(X_WP.translation(), [-0.5, 0.8, -0.6])
    post_ids = {
        gid
        for b in plant.GetBodyIndices(post)
        for gid in plant.GetCollisionGeometriesForBody(plant.get_body(b))
    }
    assert post_ids and post_ids <= set(station.scene.obstacle_geometry_ids)
    assert len(station.scene.obstacle_geometry_ids) == len(post_ids) + 1  # + the sphere


def test_yaml_snippet_names_every_top_level_field(readme_scenarios):
    """The format shown is the whole format: every Scenario field appears in the example."""
    from dataclasses import fields

    from drake_snake.scenario import Scenario

    text = code_blocks(readme_text(), "yaml")[0]
    shown = set(re.findall(r"^(\w+):", text, flags=re.M))
    assert shown == {f.name for f in fields(Scenario)}
