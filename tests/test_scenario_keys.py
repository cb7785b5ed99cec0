"""check_keys' promises that no other test reached: "a string where a number is due
is named too" (by its full path, integer or number), and unknown keys inside maps
(Drake's directives hold maps of structs) are named by their full path."""

from __future__ import annotations

import re

import pytest

from drake_snake.scenario import load_scenario


def _write(tmp_path, text):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("yaml_text", "message"),
    [
        (
            "controller: {tol_position: small}\n",
            "controller.tol_position must be a number, got 'small'",
        ),
        ("arm: {n_modules: ten}\n", "arm.n_modules must be an integer, got 'ten'"),
        ("arm: {link_length: 0.2m}\n", "arm.link_length must be a number, got '0.2m'"),
        ("segment_duration: soon\n", "segment_duration must be a number, got 'soon'"),
    ],
)
def test_a_string_where_a_number_is_due_is_named(tmp_path, yaml_text, message):
    with pytest.raises(ValueError, match=f"^s.yaml: {re.escape(message)}$"):
        load_scenario(_write(tmp_path, yaml_text))


def test_a_number_given_as_text_that_reads_as_one_is_left_to_the_loader(tmp_path):
    """'2.0e-5' reads as a float (what yaml_load_typed will do): no error of
    check_keys, and the scenario has the number."""
    from drake_snake.resources import diagrams_dir

    text = (diagrams_dir() / "obstacle.yaml").read_text()
    assert "  tol_position: 1.0e-5\n" in text
    text = text.replace("  tol_position: 1.0e-5\n", "  tol_position: '2.0e-5'\n")
    assert load_scenario(_write(tmp_path, text)).controller.tol_position == 2.0e-5


def test_an_unknown_key_inside_a_map_of_structs_is_named_by_its_full_path(tmp_path):
    text = (
        "directives:\n"
        "  - add_model:\n"
        "      name: m\n"
        "      file: package://x/y.sdf\n"
        "      default_free_body_pose:\n"
        "        body: {translation: [0, 0, 0], rotationz: !Rpy {deg: [0, 0, 0]}}\n"
    )
    path = "directives[0].add_model.default_free_body_pose.body.rotationz"
    with pytest.raises(ValueError, match=f"unknown key '{re.escape(path)}'"):
        load_scenario(_write(tmp_path, text))
