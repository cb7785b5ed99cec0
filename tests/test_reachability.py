"""The reachability map: deterministic across worker counts, its files, its bad input."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest

from drake_snake import Pipe, SnakeArm
from drake_snake.cli import main
from drake_snake.reachability import _Progress, default_feed_range, reach_map


@pytest.fixture(scope="module")
def pipe():
    # the mouth 0.4 m ahead of the base, a 90 deg turn on a 1 m arc (as curved_pipe)
    return Pipe([[0.4, 0, 0], [1.55, 0, 0], [1.55, 1.5, 0]], 0.14, blend_radius=1.0)


@pytest.fixture(scope="module")
def maps(pipe):
    arm = SnakeArm.paper()
    kwargs = dict(depths=[0.2, 0.9, 1.6, 2.1], rolls=36, clearance_margin=0.005, progress=False)
    return reach_map(arm, pipe, workers=1, **kwargs), reach_map(arm, pipe, workers=2, **kwargs)


def test_map_is_the_same_for_any_worker_count(maps):
    one, two = maps
    np.testing.assert_array_equal(one.fixed, two.fixed)
    np.testing.assert_array_equal(one.fed, two.fed)
    np.testing.assert_array_equal(one.feed, two.feed)
    assert json.dumps(one.to_dict()) == json.dumps(two.to_dict())


def test_map_contents(maps, pipe):
    rmap = maps[0]
    assert rmap.fixed.shape == rmap.fed.shape == (4, 36)
    np.testing.assert_allclose(np.degrees(rmap.rolls), np.arange(0, 360, 10))
    assert rmap.feed_range == default_feed_range(SnakeArm.paper(), pipe) == (-1.6, 0.4)
    # zero feed is one setting of the feed: what the fixed base reaches, the feed does
    assert np.all(rmap.fed[rmap.fixed])
    # near the mouth the fixed arm reaches some rolls; 2.1 m in, only with the feed
    assert rmap.fixed[0].any() and not rmap.fixed[3].any()
    assert rmap.fed[3].any()
    # the follow-the-leader feed grows with the depth and stops at the mouth
    assert np.all(np.diff(rmap.feed) > 0.0) and rmap.feed[-1] <= 0.4


def test_map_files(maps, tmp_path):
    rmap = maps[0]
    data = json.loads(rmap.write_json(tmp_path / "m.json").read_text())
    assert data["fixed_base"] == rmap.fixed.astype(int).tolist()
    assert data["reachable_fraction"]["with_feed"] == pytest.approx(rmap.fed.mean())
    png = rmap.write_png(tmp_path / "m.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"


def test_progress_bar_only_on_a_terminal():
    class Tty(io.StringIO):
        def isatty(self):
            return True

    quiet, tty = io.StringIO(), Tty()
    for stream in (quiet, tty):
        bar = _Progress(2, stream=stream)
        bar.step()
        bar.step()
    assert quiet.getvalue() == ""
    assert "2/2 depths" in tty.getvalue() and tty.getvalue().endswith("\n")
    off = Tty()
    _Progress(1, enabled=False, stream=off).step()
    assert off.getvalue() == ""


def test_reach_command(tmp_path, capsys):
    out_json, out_png = tmp_path / "r.json", tmp_path / "r.png"
    argv = ["reach", "curved_pipe", "--depths", "2", "--rolls", "4", "--workers", "1"]
    assert main([*argv, "--no-feed", "--json", str(out_json), "--png", str(out_png)]) == 0
    data = json.loads(out_json.read_text())
    assert len(data["depths_m"]) == 2 and data["with_feed"] is None
    assert out_png.is_file()
    assert "2 depths x 4 rolls" in capsys.readouterr().out


def test_bad_input(pipe):
    arm = SnakeArm.paper()
    with pytest.raises(ValueError, match="arm"):
        reach_map(None, pipe)
    with pytest.raises(ValueError, match="pipe"):
        reach_map(arm, "pipe")
    with pytest.raises(ValueError, match="depths"):
        reach_map(arm, pipe, depths=1)
    with pytest.raises(ValueError, match="depths"):
        reach_map(arm, pipe, depths=[pipe.length + 1.0])
    with pytest.raises(ValueError, match="rolls"):
        reach_map(arm, pipe, rolls=0)
    with pytest.raises(ValueError, match="workers"):
        reach_map(arm, pipe, depths=2, rolls=2, workers=0)
    with pytest.raises(ValueError, match="seed"):
        reach_map(arm, pipe, seed=-1)
    with pytest.raises(ValueError, match="feed_range"):
        reach_map(arm, pipe, feed_range="some")
    with pytest.raises(ValueError, match="mouth"):
        reach_map(arm, Pipe([[0.4, 0.2, 0], [1.5, 0.2, 0]], 0.14), depths=2, rolls=2)


def test_reach_command_without_a_feed_axis(tmp_path, capsys, monkeypatch):
    # a pipe whose mouth is off the base's x axis: the map is made with the base fixed
    import drake_snake.reachability as reachability
    from drake_snake.resources import diagrams_dir

    real = reachability.reach_map
    seen = {}

    def spy(*args, **kwargs):
        seen.update(kwargs)
        return real(*args, **kwargs)

    monkeypatch.setattr(reachability, "reach_map", spy)
    scenario = tmp_path / "off_axis.yaml"
    source = (diagrams_dir() / "curved_pipe.yaml").read_text()
    scenario.write_text(source.replace("[[0.4, 0.0, 0.0],", "[[0.4, 0.0, 0.05],"))
    argv = ["reach", str(scenario), "--depths", "2", "--rolls", "2", "--workers", "1"]
    out = [*argv, "--json", str(tmp_path / "r.json"), "--png", str(tmp_path / "r.png")]
    assert main(out) == 0
    assert seen["feed_range"] is None
    assert "the base fixed only" in capsys.readouterr().err


def test_reach_command_writes_into_out(tmp_path, capsys):
    argv = ["reach", "curved_pipe", "--depths", "2", "--rolls", "2", "--workers", "1"]
    assert main([*argv, "--no-feed", "--no-progress", "--out", str(tmp_path / "o")]) == 0
    assert (tmp_path / "o" / "curved_pipe_reach.json").is_file()
    assert (tmp_path / "o" / "curved_pipe_reach.png").is_file()
    assert capsys.readouterr().err == ""
