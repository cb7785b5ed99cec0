"""Scenario data: the built-in YAMLs load, targets are well-formed, bad data is named."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from drake_snake import SnakeArm
from drake_snake.pipe import Pipe
from drake_snake.scenario import (
    PipeConfig,
    Scenario,
    TargetsConfig,
    builtin_scenario_names,
    load_scenario,
    pose_from_xyz_rpy,
    scenario_dir,
    transported_frames,
)

BUILTIN = ("curved_pipe", "obstacle", "s_bend", "straight_roll")
#: gauntlet pipes as scenarios: a few certified waypoints each (fewer than BUILTIN's)
GAUNTLET = ("gauntlet_elbow", "gauntlet_helix", "gauntlet_s_bend")
PIPE_SCENARIOS = ("curved_pipe", "s_bend", "straight_roll", *GAUNTLET)


@pytest.fixture(scope="module")
def scenarios():
    return {name: load_scenario(name) for name in BUILTIN + GAUNTLET}


def _write(tmp_path, text, name="s.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _rotation_angle(R):
    return math.acos(max(-1.0, min(1.0, 0.5 * (np.trace(R) - 1.0))))


# ---------------------------------------------------------------------- loading
def test_builtin_scenarios_are_listed_and_live_in_scenario_dir():
    # and the insertion on a base feed (tests/test_insertion_station.py), and the file
    # shared with a HardwareStation (tests/test_hardware_station.py)
    extra = ("insertion", "insertion_pose", "hardware_station")
    assert builtin_scenario_names() == sorted((*BUILTIN, *GAUNTLET, *extra))
    for name in BUILTIN + GAUNTLET:
        assert (scenario_dir() / f"{name}.yaml").is_file()


@pytest.mark.parametrize("name", BUILTIN)
def test_builtin_scenario_loads_by_name_and_by_path(name, scenarios):
    sc = scenarios[name]
    assert isinstance(sc, Scenario) and sc.name == name
    again = load_scenario(scenario_dir() / f"{name}.yaml")
    np.testing.assert_array_equal(again.make_targets(), sc.make_targets())
    assert load_scenario(str(scenario_dir() / f"{name}.yaml")).name == name


@pytest.mark.parametrize("name", BUILTIN)
def test_builtin_scenarios_use_the_paper_arm(name, scenarios):
    arm = scenarios[name].make_arm()
    paper = SnakeArm.paper()
    assert arm.n_modules == paper.n_modules
    np.testing.assert_allclose(arm.link_lengths, paper.link_lengths)
    np.testing.assert_allclose(arm.link_radii, paper.link_radii)
    np.testing.assert_allclose(arm.q_upper, paper.q_upper)
    np.testing.assert_allclose(arm.q_lower, paper.q_lower)
    if name in PIPE_SCENARIOS:
        assert scenarios[name].make_pipe().radius == 0.14
        scenarios[name].make_pipe().check_arm(arm, scenarios[name].controller.clearance_margin)


def test_an_empty_file_and_an_empty_mapping_fail_with_the_packages_message(tmp_path):
    with pytest.raises(ValueError, match=r"empty.yaml: the file is empty; a scenario is a YAML"):
        load_scenario(_write(tmp_path, "", "empty.yaml"))
    with pytest.raises(ValueError, match=r"empty.yaml: the file is empty"):
        load_scenario(_write(tmp_path, "# only a comment\n", "empty.yaml"))
    # every field has a default, but the default targets (along a centerline) need a pipe
    with pytest.raises(ValueError, match=r"braces.yaml: targets.kind 'centerline' \(the default"):
        load_scenario(_write(tmp_path, "{}\n", "braces.yaml"))
    # with a pipe, the rest of the defaults make a scenario that validates
    sc = load_scenario(
        _write(tmp_path, "pipe: {centerline: [[0.4, 0, 0], [2.5, 0, 0]], radius: 0.14}\n")
    )
    assert sc.make_targets().shape == (50, 4, 4)


def test_unknown_key_is_rejected_naming_it(tmp_path):
    top = _write(tmp_path, "name: x\nbogus_key: 1\n")
    with pytest.raises(ValueError, match="'bogus_key'"):
        load_scenario(top)
    nested = _write(tmp_path, "arm:\n  n_modulez: 10\n", "nested.yaml")
    with pytest.raises(ValueError, match=r"'arm\.n_modulez'"):
        load_scenario(nested)


@pytest.mark.parametrize(
    ("yaml_text", "path"),
    [
        ("plant_config: {time_stepp: 0.001}\n", "plant_config.time_stepp"),
        ("simulator_config: {target_realtime: 1.0}\n", "simulator_config.target_realtime"),
        ("visualization: {publish_proxmity: true}\n", "visualization.publish_proxmity"),
        ("arm: {X_WB: {rotation: !Rpy {degs: [0, 0, 1]}}}\n", "arm.X_WB.rotation.degs"),
        (
            "obstacles:\n  - {name: a}\n  - {name: b, X_WO: {xyz: [0, 0, 0]}}\n",
            "obstacles[1].X_WO.xyz",
        ),
        (
            "directives:\n  - add_model: {name: m, file: 'package://x/y.sdf', weld: 1}\n",
            "directives[0].add_model.weld",
        ),
        (
            "targets: {kind: poses, poses: [{translation: [1, 0, 0], rpy: 1}]}\n",
            "targets.poses[0].rpy",
        ),
        ("controller: {tol_positon: 1.0e-5}\n", "controller.tol_positon"),
    ],
)
def test_unknown_key_is_named_by_its_full_path(tmp_path, yaml_text, path):
    """Deep in Drake's own config structs too (dataclasses, lists, tagged variants)."""
    with pytest.raises(ValueError, match=f"unknown key '{re.escape(path)}'"):
        load_scenario(_write(tmp_path, yaml_text))


@pytest.mark.parametrize(
    ("yaml_text", "path", "count"),
    [
        ("arm: {X_WB: {translation: [0, 0]}}\n", "arm.X_WB.translation", 2),
        ("arm: {X_WB: {rotation: !Rpy {deg: [0, 0, 1, 2]}}}\n", "arm.X_WB.rotation.deg", 4),
        ("targets: {kind: poses, poses: [{translation: [1, 0, 0, 0]}]}\n",
         "targets.poses[0].translation", 4),
    ],
)  # fmt: skip
def test_a_vector_of_the_wrong_length_is_named_by_its_full_path(tmp_path, yaml_text, path, count):
    with pytest.raises(ValueError, match=rf"{re.escape(path)} must hold 3 numbers, got {count}"):
        load_scenario(_write(tmp_path, yaml_text))


def test_name_defaults_to_the_file_stem(tmp_path):
    text = (scenario_dir() / "curved_pipe.yaml").read_text(encoding="utf-8")
    unnamed = "\n".join(line for line in text.splitlines() if not line.startswith("name:"))
    sc = load_scenario(_write(tmp_path, unnamed, "my_pipe_run.yaml"))
    assert sc.name == "my_pipe_run"
    assert load_scenario(_write(tmp_path, "name: given\n" + unnamed, "other.yaml")).name == "given"


def test_drake_config_structs_are_read(tmp_path):
    from pydrake.multibody.plant import MultibodyPlantConfig
    from pydrake.systems.analysis import SimulatorConfig
    from pydrake.visualization import VisualizationConfig

    sc = load_scenario(
        _write(
            tmp_path,
            "pipe:\n  centerline: [[0.1, 0, 0], [2.5, 0, 0]]\n"
            "targets: {kind: centerline, s_start: 1.0, s_end: 1.2, count: 3}\n"
            "plant_config: {time_step: 0.002, discrete_contact_approximation: lagged}\n"
            "simulator_config: {target_realtime_rate: 0.5, publish_every_time_step: true}\n"
            "visualization: {publish_proximity: false, publish_period: 0.05}\n"
            "directives:\n"
            "  - add_model: {name: extra_arm, file: 'package://drake_snake/snake_arm.sdf'}\n"
            "  - add_weld: {parent: world, child: 'extra_arm::base',\n"
            "      X_PC: {translation: [0, 3, 0], rotation: !Rpy {deg: [0, 0, 45]}}}\n",
        )
    )
    assert isinstance(sc.plant_config, MultibodyPlantConfig)
    assert sc.plant_config.time_step == 0.002 == sc.plant_time_step
    assert sc.plant_config.discrete_contact_approximation == "lagged"
    assert isinstance(sc.simulator_config, SimulatorConfig)
    assert sc.simulator_config.target_realtime_rate == 0.5
    assert sc.simulator_config.publish_every_time_step
    assert isinstance(sc.visualization, VisualizationConfig)
    assert not sc.visualization.publish_proximity and sc.visualization.publish_period == 0.05
    assert sc.visualization.publish_illustration  # the defaults stay where not given
    assert [d.add_model.name for d in sc.directives if d.add_model] == ["extra_arm"]
    (weld,) = [d.add_weld for d in sc.directives if d.add_weld]
    X = weld.X_PC.GetDeterministicValue()
    np.testing.assert_allclose(X.translation(), [0, 3, 0])
    np.testing.assert_allclose(X.rotation().ToRollPitchYaw().yaw_angle(), math.pi / 4)


def test_poses_use_drakes_transform_schema(tmp_path):
    from pydrake.math import RigidTransform, RollPitchYaw

    sc = load_scenario(
        _write(
            tmp_path,
            "targets:\n  kind: poses\n  poses:\n"
            "    - {translation: [1.5, 0.1, 0.2]}\n"
            "    - {translation: [1.5, 0.1, 0.2], rotation: !Rpy {deg: [10, 20, 30]}}\n"
            "    - translation: [1.4, 0.0, 0.3]\n"
            "      rotation: !AngleAxis {angle_deg: 90, axis: [0, 0, 1]}\n"
            "obstacles:\n  - name: ball\n    shape: sphere\n    size: [0.05]\n"
            "    X_WO: {translation: [0.5, 0.5, 0], rotation: !Rpy {deg: [0, 0, 30]}}\n",
        )
    )
    X = sc.make_targets()
    np.testing.assert_allclose(X[0], RigidTransform([1.5, 0.1, 0.2]).GetAsMatrix4(), atol=1e-15)
    expect = RigidTransform(RollPitchYaw(np.radians([10, 20, 30])), [1.5, 0.1, 0.2])
    np.testing.assert_allclose(X[1], expect.GetAsMatrix4(), atol=1e-15)
    np.testing.assert_allclose(X[2][:3, :3], [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)
    (ball,) = sc.obstacles
    np.testing.assert_allclose(ball.xyz, [0.5, 0.5, 0])
    np.testing.assert_allclose(ball.rpy, [0, 0, math.radians(30)], atol=1e-15)


def test_wrong_type_is_rejected(tmp_path):
    path = _write(tmp_path, "arm:\n  link_length: [0.2]\n")
    with pytest.raises(ValueError, match="link_length"):
        load_scenario(path)


def test_unknown_name_and_missing_file(tmp_path):
    with pytest.raises(ValueError, match="curved_pipe"):  # lists the built-in names
        load_scenario("no_such_scenario")
    with pytest.raises(ValueError, match="does not exist"):
        load_scenario(tmp_path / "missing.yaml")


def test_a_partial_yaml_keeps_the_defaults(tmp_path):
    path = _write(
        tmp_path,
        "name: short\n"
        "pipe:\n  centerline: [[0.1, 0, 0], [2.5, 0, 0]]\n"
        "targets:\n  kind: centerline\n  s_start: 1.0\n  s_end: 1.2\n  count: 5\n",
    )
    sc = load_scenario(path)
    assert sc.pipe.radius == 0.14 and sc.pipe.blend_radius == 0.0
    assert sc.arm.n_modules == 10 and sc.controller.method == "scfabrik"
    assert sc.obstacles == [] and sc.settle_time == 0.5
    np.testing.assert_allclose(
        sc.make_targets()[:, :3, 3], [[1.1 + 0.05 * i, 0, 0] for i in range(5)]
    )


@pytest.mark.parametrize(
    ("yaml_text", "match"),
    [
        ("targets:\n  kind: spiral\n", "targets.kind"),
        ("targets:\n  kind: centerline\n  s_end: 1.0\n", "needs a pipe"),
        ("pipe:\n  centerline: [[0, 0, 0], [1, 0, 0]]\ntargets:\n  s_end: 1.5\n", "s_end"),
        ("pipe:\n  centerline: [[0, 0, 0], [1, 0, 0]]\ntargets:\n  count: 0\n", "count"),
        ("pipe:\n  centerline: [[0, 0, 0]]\n", "at least 2 points"),
        ("pipe:\n  centerline: [[0, 0, 0], [1, 0, 0]]\n  radius: -1\n", "radius"),
        ("targets:\n  kind: poses\n  poses: [[1, 0, 0]]\n", "poses"),
        ("targets:\n  kind: poses\n", "targets.poses"),
        ("arm:\n  n_modules: 0\n", "n_modules"),
        ("arm:\n  joint_limit: 0.0\n", "joint_limit"),
        ("arm:\n  X_WB: {translation: [0, 0]}\n", "translation"),
        ("arm:\n  X_WB: {base_frame: elsewhere}\n", "arm.X_WB must be given in the world"),
        ("arm:\n  X_WB: {rotation: !Uniform {}}\n", "arm.X_WB must be deterministic"),
        ("plant_config:\n  time_step: 0.0\n", "plant_config.time_step"),
        ("simulator_config:\n  target_realtime_rate: -1.0\n", "target_realtime_rate"),
        ("obstacles:\n  - shape: cone\n", "shape"),
        ("obstacles:\n  - shape: sphere\n    size: [0.1, 0.2]\n", "size"),
        ("obstacles:\n  - {name: a}\n  - {name: a}\n", "unique"),
        ("controller:\n  method: magic\n", "controller.method"),
        ("controller:\n  mode: roll\n", "controller.mode"),
        ("controller:\n  clearance_margin: -0.1\n", "clearance_margin"),
        ("segment_duration: 0.0\n", "segment_duration"),
        ("settle_time: -1.0\n", "settle_time"),
    ],
)
def test_bad_values_are_value_errors_naming_them(tmp_path, yaml_text, match):
    base = "targets:\n  kind: poses\n  poses: [{translation: [1, 0, 0]}]\n"
    if "targets:" in yaml_text:
        base = ""
    path = _write(tmp_path, base + yaml_text)
    with pytest.raises(ValueError, match=match):
        load_scenario(path)


# ---------------------------------------------------------------------- targets
@pytest.mark.parametrize("name", BUILTIN)
def test_targets_are_proper_poses(name, scenarios):
    X = scenarios[name].make_targets()
    assert X.ndim == 3 and X.shape[1:] == (4, 4) and X.shape[0] >= 50
    np.testing.assert_array_equal(X[:, 3], np.tile([0.0, 0.0, 0.0, 1.0], (X.shape[0], 1)))
    R = X[:, :3, :3]
    np.testing.assert_allclose(
        np.einsum("nji,njk->nik", R, R), np.tile(np.eye(3), (len(R), 1, 1)), atol=1e-12
    )
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)


@pytest.mark.parametrize("name", PIPE_SCENARIOS)
def test_every_tool_position_lies_inside_the_bore(name, scenarios):
    sc = scenarios[name]
    arm = sc.make_arm()
    X_WT = sc.make_targets()
    X_BW = np.linalg.inv(arm.X_WB)
    p_B = (X_BW[:3, :3] @ X_WT[:, :3, 3].T).T + X_BW[:3, 3]
    pipe = sc.make_pipe()
    free = pipe.radius - float(np.max(arm.link_radii)) - sc.controller.clearance_margin
    assert np.all(pipe.entry_distance(p_B) > 0.0)
    assert np.all(pipe.distance(p_B) <= free)
    # the targets sit on the centerline itself (within the arcs' chord tolerance)
    assert np.all(pipe.distance(p_B) <= pipe.chord_tolerance * (1 + 1e-9) + 1e-12)
    # and deep enough that the tool and its last link are inside the pipe
    assert np.all(pipe.entry_distance(p_B) > arm.link_lengths[-1])


@pytest.mark.parametrize("name", PIPE_SCENARIOS)
def test_make_pipe_is_the_world_pipe_in_the_base_frame(name, scenarios):
    sc = scenarios[name]
    X_WB = sc.make_arm().X_WB
    world, base = sc.make_pipe_world(), sc.make_pipe()
    moved = base.transformed(X_WB)
    np.testing.assert_allclose(moved.vertices, world.vertices, atol=1e-12)
    np.testing.assert_allclose(X_WB[:3, :3] @ base.entry_normal, world.entry_normal, atol=1e-12)
    assert base.length == pytest.approx(world.length)


def test_straight_roll_pipe_is_along_the_base_x_axis(scenarios):
    # the base is turned 90 deg and lifted in the world; in B the pipe starts 5 cm ahead
    pipe = scenarios["straight_roll"].make_pipe()
    np.testing.assert_allclose(pipe.entry_point, [0.05, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(pipe.entry_normal, [1.0, 0.0, 0.0], atol=1e-12)


@pytest.mark.parametrize("name", ("curved_pipe", "s_bend"))
def test_centerline_targets_follow_the_tangent_evenly(name, scenarios):
    sc = scenarios[name]
    pipe = sc.make_pipe_world()
    X = sc.make_targets()
    t = sc.targets
    s = np.linspace(t.s_start, t.s_end, t.count)
    for Xi, si in zip(X, s, strict=True):
        p, tangent = pipe.point_at(si)
        np.testing.assert_allclose(Xi[:3, 3], p, atol=1e-12)
        np.testing.assert_allclose(Xi[:3, 0], tangent, atol=1e-12)
    # evenly spaced: consecutive chords equal the arc-length step to second order
    gaps = np.linalg.norm(np.diff(X[:, :3, 3], axis=0), axis=1)
    step = abs(t.s_end - t.s_start) / (t.count - 1)
    np.testing.assert_allclose(gaps, step, rtol=1e-4)
    assert step <= 0.005
    # smooth orientation: consecutive waypoints turn by about step / bend radius
    turns = [_rotation_angle(A[:3, :3].T @ B[:3, :3]) for A, B in zip(X[:-1], X[1:], strict=True)]
    assert max(turns) <= step / sc.pipe.blend_radius * (1 + 1e-6)


def test_constant_roll_keeps_the_bend_plane_axis(scenarios):
    # roll 0 in a pipe bending in the base's x-y plane keeps z vertical (a yaw-only
    # arm's frame); in the S-bend's x-z plane it keeps y horizontal
    Xa = scenarios["curved_pipe"].make_targets()
    np.testing.assert_allclose(Xa[:, :3, 2], np.tile([0.0, 0.0, 1.0], (len(Xa), 1)), atol=1e-12)
    Xc = scenarios["s_bend"].make_targets()
    np.testing.assert_allclose(Xc[:, :3, 1], np.tile([0.0, 1.0, 0.0], (len(Xc), 1)), atol=1e-12)


def test_roll_in_place_sweeps_the_roll_and_holds_the_tool(scenarios):
    sc = scenarios["straight_roll"]
    X = sc.make_targets()
    t = sc.targets
    np.testing.assert_allclose(X[:, :3, 3], np.tile(X[0, :3, 3], (len(X), 1)), atol=1e-15)
    np.testing.assert_allclose(X[:, :3, 0], np.tile(X[0, :3, 0], (len(X), 1)), atol=1e-12)
    # roll about the fixed pointing axis relative to the roll-0 frame
    R0 = transported_frames(sc.make_pipe_world(), [t.s_start], sc.make_arm().X_WB[:3, 1])[0]
    roll = np.array([math.atan2(R0[:, 2] @ Xi[:3, 1], R0[:, 1] @ Xi[:3, 1]) for Xi in X])
    mid = len(X) // 2
    assert roll[0] == pytest.approx(math.radians(-30.0))
    assert roll[mid] == pytest.approx(math.radians(30.0))
    assert roll[-1] == pytest.approx(math.radians(-30.0))
    np.testing.assert_allclose(np.abs(np.diff(roll)), math.radians(2.0), atol=1e-12)
    # the tool is still, deep in the pipe: 1.8 m along it, pointing along it
    pipe = sc.make_pipe()
    X_B = np.linalg.inv(sc.make_arm().X_WB) @ X[0]
    np.testing.assert_allclose(X_B[:3, 3], [1.85, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(X_B[:3, 0], pipe.entry_normal, atol=1e-12)


def test_obstacle_scenario_has_a_bar_next_to_the_body_not_the_tool(scenarios):
    sc = scenarios["obstacle"]
    assert sc.pipe is None and sc.make_pipe() is None and sc.make_pipe_world() is None
    (bar,) = sc.obstacles
    assert bar.shape == "box"
    bar.validate()
    X = sc.make_targets()
    p = X[:, :3, 3]
    gaps = np.linalg.norm(np.diff(p, axis=0), axis=1)
    np.testing.assert_allclose(gaps, gaps[0], rtol=1e-3)  # poses written to 1 um
    assert gaps[0] <= 0.01
    # the bar is between base and tool, clear of the tool's path ...
    np.testing.assert_array_equal(bar.pose()[:3, :3], np.eye(3))
    lo = np.array(bar.xyz) - 0.5 * np.array(bar.size)
    hi = np.array(bar.xyz) + 0.5 * np.array(bar.size)
    assert np.all(p[:, 0] > hi[0] + 0.5)
    # ... and cuts the straight line from the base to every tool position, with the
    # link radius: the bar's bottom face is less than a link radius above it
    for pt in p:
        x = 0.5 * (lo[0] + hi[0])
        line = pt * x / pt[0]
        assert lo[1] < line[1] < hi[1]
        assert lo[2] - line[2] < sc.make_arm().link_radii[0]


# ---------------------------------------------------------------------- frames, timing
def test_transported_frames_do_not_twist_on_a_non_planar_pipe():
    pts = [[0, 0, 0], [1, 0, 0], [1.5, 0.7, 0.2], [1.6, 1.4, 1.0], [2.5, 1.8, 1.2]]
    pipe = Pipe(pts, 0.14, blend_radius=0.3)
    s = np.linspace(0.0, pipe.length, 800)
    R = transported_frames(pipe, s, [0.0, 1.0, 0.0])
    np.testing.assert_allclose(
        np.einsum("nji,njk->nik", R, R), np.tile(np.eye(3), (800, 1, 1)), atol=1e-12
    )
    for Ri, si in zip(R, s, strict=True):
        np.testing.assert_allclose(Ri[:, 0], pipe.point_at(si)[1], atol=1e-12)
    # no twist: the normal axes never turn about the tangent (to first order in ds)
    ds = s[1] - s[0]
    twist = [abs(R[i + 1][:, 1] @ R[i][:, 2]) for i in range(len(s) - 1)]
    assert max(twist) < 0.05 * ds
    # the start frame's y is the hint, made normal to the entry direction
    np.testing.assert_allclose(R[0][:, 1], [0.0, 1.0, 0.0], atol=1e-12)
    # a hint along the entry direction still gives a proper frame
    R2 = transported_frames(pipe, [0.0], [1.0, 0.0, 0.0])[0]
    np.testing.assert_allclose(R2.T @ R2, np.eye(3), atol=1e-12)


def test_sharp_corner_frames_turn_at_the_vertex():
    pipe = Pipe([[0, 0, 0], [1, 0, 0], [1, 1, 0]], 0.14)
    R = transported_frames(pipe, [0.5, 1.5], [0.0, 1.0, 0.0])
    np.testing.assert_allclose(R[0], np.eye(3), atol=1e-12)
    np.testing.assert_allclose(R[1], [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-12)


def test_pose_from_xyz_rpy_matches_drake():
    from pydrake.math import RigidTransform, RollPitchYaw

    xyz, rpy = [0.3, -0.2, 1.1], [0.4, -0.7, 2.1]
    expect = RigidTransform(RollPitchYaw(rpy), xyz).GetAsMatrix4()
    np.testing.assert_allclose(pose_from_xyz_rpy(xyz, rpy), expect, atol=1e-15)


def test_base_pose_reaches_the_arm(scenarios):
    from pydrake.math import RigidTransform, RollPitchYaw

    sc = scenarios["straight_roll"]
    # the YAML says translation [0, 0, 0.5], rotation !Rpy {deg: [0, 0, 90]}
    expect = RigidTransform(RollPitchYaw(0.0, 0.0, math.pi / 2), [0.0, 0.0, 0.5]).GetAsMatrix4()
    np.testing.assert_allclose(sc.make_arm().X_WB, expect, atol=1e-15)


@pytest.mark.parametrize("name", BUILTIN)
def test_duration_and_waypoint_times(name, scenarios):
    sc = scenarios[name]
    n = sc.make_targets().shape[0]
    times = sc.waypoint_times()
    np.testing.assert_allclose(times, sc.settle_time + sc.segment_duration * np.arange(n))
    assert sc.duration() == pytest.approx(sc.settle_time + (n - 1) * sc.segment_duration)


def test_programmatic_scenario():
    sc = Scenario(
        name="demo",
        pipe=PipeConfig(centerline=[[0.2, 0.0, 0.0], [3.0, 0.0, 0.0]]),
        targets=TargetsConfig(kind="centerline", s_start=1.0, s_end=1.5, count=11, roll=0.3),
    )
    sc.validate()
    X = sc.make_targets()
    assert X.shape == (11, 4, 4)
    # roll 0.3 about the tangent (+x) from the base frame
    np.testing.assert_allclose(X[0, :3, 1], [0.0, math.cos(0.3), math.sin(0.3)], atol=1e-12)
    assert Scenario().make_pipe() is None
    with pytest.raises(ValueError, match="needs a pipe"):
        Scenario().make_targets()


def test_the_station_builds_its_plant_from_plant_config(tmp_path):
    from pydrake.multibody.plant import DiscreteContactApproximation

    from drake_snake.station import MakeSnakeStation

    sc = load_scenario(
        _write(
            tmp_path,
            "targets:\n  kind: poses\n  poses: [{translation: [1.8, 0.2, 0.1]}]\n"
            "plant_config: {time_step: 0.002, discrete_contact_approximation: similar}\n",
        )
    )
    plant = MakeSnakeStation(sc).plant()
    assert plant.time_step() == 0.002
    assert plant.get_discrete_contact_approximation() == DiscreteContactApproximation.kSimilar
