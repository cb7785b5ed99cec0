"""Angles out of their range are a ValueError that suggests the radians they probably
meant, and a scenario may give every angle field in degrees (``<field>_deg``)."""

import math
import textwrap

import pytest

from drake_snake.scenario import DEGREE_FIELDS, ControllerParams, load_scenario

PIPE = """
pipe: {centerline: [[0.4, 0.0, 0.0], [2.5, 0.0, 0.0]], radius: 0.14}
targets: {kind: centerline, s_start: 1.0, s_end: 1.1, count: 3}
"""


def _load(tmp_path, text):
    path = tmp_path / "s.yaml"
    path.write_text(textwrap.dedent(PIPE) + textwrap.dedent(text), encoding="utf-8")
    return load_scenario(path)


def test_a_joint_limit_in_degrees_is_rejected_with_the_radians_it_meant(tmp_path):
    with pytest.raises(ValueError, match=r"arm\.joint_limit .*did you mean 45 deg = 0\.785\?"):
        _load(tmp_path, "arm: {joint_limit: 45}\n")
    with pytest.raises(ValueError, match=r"arm\.joint_limit_deg: 45"):
        _load(tmp_path, "arm: {joint_limit: 45}\n")


def test_an_orientation_tolerance_above_a_half_turn_is_rejected(tmp_path):
    with pytest.raises(ValueError, match=r"controller\.tol_orientation .*5 deg = 0\.0873"):
        _load(tmp_path, "controller: {tol_orientation: 5}\n")
    # in code the hint names no YAML field
    with pytest.raises(ValueError, match=r"params\.tol_orientation .*10 deg = 0\.175\?$"):
        ControllerParams(tol_orientation=10.0).validate("params")
    ControllerParams(tol_orientation=math.pi).validate("params")


def test_a_roll_beyond_a_turn_is_rejected(tmp_path):
    with pytest.raises(ValueError, match=r"targets\.roll .*90 deg = 1\.57"):
        _load(tmp_path, "targets: {roll: 90}\n")


def test_degree_fields_load_as_radians(tmp_path):
    s = _load(
        tmp_path,
        """
        arm: {joint_limit_deg: 45}
        targets: {roll_deg: 10}
        controller: {tol_orientation_deg: 0.01, max_joint_speed_deg: 90}
        """,
    )
    assert s.arm.joint_limit == pytest.approx(math.pi / 4, abs=1e-15)
    assert s.targets.roll == pytest.approx(math.radians(10.0), abs=1e-15)
    assert s.controller.tol_orientation == pytest.approx(math.radians(0.01), abs=1e-18)
    assert s.controller.max_joint_speed == pytest.approx(math.pi / 2, abs=1e-15)
    assert s.make_arm().q_upper[0] == pytest.approx(math.pi / 4, abs=1e-15)


def test_every_degree_field_names_an_angle_field():
    from drake_snake.scenario import Scenario

    for section, names in DEGREE_FIELDS.items():
        config = getattr(Scenario(), section)
        for name in names:
            assert isinstance(getattr(config, name), float), (section, name)


def test_an_angle_given_both_ways_or_as_text_is_rejected(tmp_path):
    with pytest.raises(ValueError, match=r"arm\.joint_limit and arm\.joint_limit_deg"):
        _load(tmp_path, "arm: {joint_limit: 0.5, joint_limit_deg: 30}\n")
    with pytest.raises(ValueError, match=r"arm\.joint_limit_deg"):
        _load(tmp_path, "arm: {joint_limit_deg: [45]}\n")
    with pytest.raises(ValueError, match=r"arm\.joint_limit_deg"):
        _load(tmp_path, "arm: {joint_limit_deg: '45'}\n")
    # a _deg key that is no angle field is still an unknown key
    with pytest.raises(ValueError, match=r"unknown key 'arm\.link_length_deg'"):
        _load(tmp_path, "arm: {link_length_deg: 3}\n")
