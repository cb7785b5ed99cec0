"""The API reference's inputs: every ``.. pydrake_system::`` block of the package names
the ports its system really declares, and the docs' extension rejects a broken block.

(`make docs` builds the reference itself with warnings as errors; CI runs it.)
"""

from __future__ import annotations

import importlib.util
import inspect
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _extension():
    spec = importlib.util.spec_from_file_location(
        "_pydrake_system", ROOT / "docs" / "_ext" / "pydrake_system.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _block(cls):
    """The YAML of the class docstring's pydrake_system block."""
    lines = inspect.getdoc(cls).splitlines()
    start = lines.index(".. pydrake_system::") + 1
    body = []
    for line in lines[start:]:
        if line and not line.startswith(" "):
            break
        body.append(line)
    return "\n".join(body)


def _systems():
    """(class, an instance) of every documented system of the package."""
    from drake_snake import InsertionController, Pipe, ScfabrikController, SnakeArm
    from drake_snake.station import InsertionSource, TargetSource

    arm = SnakeArm.paper()
    feed_arm = SnakeArm.paper(feed_range=(0.0, 2.1))
    pipe = Pipe([[2.1, 0, 0], [2.7, 0, 0], [3.05, 0.61, 0]], radius=0.07, blend_radius=0.5)
    return [
        (ScfabrikController, ScfabrikController(arm, 0.01)),
        (InsertionController, InsertionController(feed_arm, pipe, 0.01)),
        (TargetSource, TargetSource(np.array([arm.fk(np.zeros(arm.nq))]), 0.5, 0.1)),
        (InsertionSource, InsertionSource([0.1, 0.2], pipe, np.eye(4), 0.5, 0.1)),
    ]


def _port_names(system, kind):
    count = getattr(system, f"num_{kind}_ports")()
    return [getattr(system, f"get_{kind}_port")(i).get_name() for i in range(count)]


def test_every_documented_system_block_names_its_ports():
    ext = _extension()
    for cls, system in _systems():
        spec = ext.parse_spec(_block(cls))
        assert spec["name"] == cls.__name__
        for kind in ("input", "output"):
            documented = [p.removesuffix(" (optional)") for p in spec[f"{kind}_ports"]]
            assert documented == _port_names(system, kind), (cls.__name__, kind)


def test_every_system_block_of_the_package_is_checked():
    import drake_snake

    found = set()
    for path in Path(drake_snake.__file__).parent.rglob("*.py"):
        text = path.read_text(encoding="utf-8")
        found.update(
            line.split("name:")[1].strip()
            for i, line in enumerate(text.splitlines())
            if line.strip().startswith("name:") and ".. pydrake_system::" in text
        )
    assert found == {cls.__name__ for cls, _ in _systems()}


@pytest.mark.parametrize(
    "text, message",
    [
        ("", "expected a mapping"),
        ("- a\n- b", "expected a mapping"),
        ("input_ports: [u]", "'name' must be a non-empty string"),
        ("name: S\ninputs: [u]", "unknown keys ['inputs']"),
        ("name: S\noutput_ports: u", "must be a list of port names"),
        ("name: S\ninput_ports: [[u]]", "must be a list of port names"),
        ("name: [S", "not YAML"),
    ],
)
def test_a_broken_block_is_an_error_naming_it(text, message):
    ext = _extension()
    with pytest.raises(ext.SystemSpecError) as info:
        ext.parse_spec(text)
    assert message in str(info.value)


def test_the_diagram_draws_every_port_and_escapes_names():
    ext = _extension()
    spec = ext.parse_spec("name: A<B\ninput_ports: [u, v (optional)]\noutput_ports: [y]")
    html = ext.system_html(spec)
    assert "A&lt;B" in html and "A<B" not in html
    assert "u&rarr;" in html and "v (optional)&rarr;" in html and "&rarr;y" in html
