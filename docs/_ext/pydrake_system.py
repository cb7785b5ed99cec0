"""Sphinx extension: the ``.. pydrake_system::`` directive of Drake's own docs.

A docstring of a Drake system names its ports in YAML::

    .. pydrake_system::

        name: ScfabrikController
        input_ports:
        - X_WT_desired
        - q_measured (optional)
        output_ports:
        - q_commanded

In HTML it is drawn as Drake draws it: the inputs with arrows into a grey box holding
the name, the outputs with arrows out of it. Other builders get the same as a table.
A block that is not such a mapping (no ``name``, an unknown key, a port that is not a
string) is an error of the build, so a broken system diagram fails ``make docs``.
"""

from __future__ import annotations

import html

from docutils import nodes
from docutils.parsers.rst import Directive
from sphinx.application import Sphinx
from sphinx.util import logging

logger = logging.getLogger(__name__)

KEYS = ("name", "input_ports", "output_ports")


class SystemSpecError(ValueError):
    """A ``pydrake_system`` block that does not describe a system."""


def parse_spec(text: str) -> dict[str, object]:
    """The block's YAML as {name, input_ports, output_ports}; a SystemSpecError names
    what is wrong."""
    import yaml  # pydrake reads YAML with PyYAML
    from pydrake.common.yaml import yaml_load_data

    try:
        data = yaml_load_data(text) if text.strip() else None
    except (RuntimeError, yaml.YAMLError) as e:
        raise SystemSpecError(f"not YAML: {e}") from None
    if not isinstance(data, dict):
        raise SystemSpecError(f"expected a mapping with {', '.join(KEYS)}, got {data!r}")
    unknown = sorted(set(data) - set(KEYS))
    if unknown:
        raise SystemSpecError(f"unknown keys {unknown}; the keys are {list(KEYS)}")
    name = data.get("name")
    if not isinstance(name, str) or not name.strip():
        raise SystemSpecError("'name' must be a non-empty string")
    spec: dict[str, object] = {"name": name.strip()}
    for key in ("input_ports", "output_ports"):
        ports = data.get(key) or []
        if not isinstance(ports, list) or not all(isinstance(p, str) and p.strip() for p in ports):
            raise SystemSpecError(f"'{key}' must be a list of port names, got {ports!r}")
        spec[key] = [p.strip() for p in ports]
    return spec


def system_html(spec: dict[str, object]) -> str:
    """The port diagram as Drake's documentation draws it (an HTML table)."""

    def column(ports, arrow_after):
        rows = []
        for port in ports:
            label = html.escape(port)
            text = f"{label}&rarr;" if arrow_after else f"&rarr;{label}"
            align = "right" if arrow_after else "left"
            rows.append(f'<tr><td align="{align}" style="padding:5px 0px 5px 0px">{text}</td></tr>')
        return (
            '<td style="vertical-align:middle"><table cellspacing="0" cellpadding="0">'
            + "".join(rows)
            + "</table></td>"
        )

    box = (
        '<td align="center" style="border:solid;padding-left:20px;padding-right:20px;'
        'vertical-align:middle" bgcolor="#F0F0F0">' + html.escape(spec["name"]) + "</td>"
    )
    return (
        '<table class="pydrake-system" align="center" cellpadding="0" cellspacing="0">'
        '<tr align="center">'
        + column(spec["input_ports"], arrow_after=True)
        + box
        + column(spec["output_ports"], arrow_after=False)
        + "</tr></table>"
    )


def system_table(spec: dict[str, object]) -> nodes.table:
    """The same ports as a docutils table (input | system | output), for any builder."""
    inputs, outputs = spec["input_ports"], spec["output_ports"]
    rows = max(len(inputs), len(outputs), 1)
    table = nodes.table(classes=["pydrake-system"])
    group = nodes.tgroup(cols=3)
    table += group
    for _ in range(3):
        group += nodes.colspec(colwidth=1)
    head = nodes.thead()
    group += head
    header = nodes.row()
    for title in ("input ports", "system", "output ports"):
        header += nodes.entry("", nodes.paragraph(text=title))
    head += header
    body = nodes.tbody()
    group += body
    for i in range(rows):
        row = nodes.row()
        cells = (
            inputs[i] if i < len(inputs) else "",
            spec["name"] if i == 0 else "",
            outputs[i] if i < len(outputs) else "",
        )
        for cell in cells:
            row += nodes.entry("", nodes.paragraph(text=cell))
        body += row
    return table


class PydrakeSystemDirective(Directive):
    """``.. pydrake_system::`` followed by an indented YAML block."""

    has_content = True

    def run(self) -> list[nodes.Node]:
        try:
            spec = parse_spec("\n".join(self.content))
        except SystemSpecError as e:
            raise self.error(f"pydrake_system: {e}") from None
        raw = nodes.raw("", system_html(spec), format="html")
        only_html = nodes.container(classes=["pydrake-system-html"])
        only_html += raw
        container = nodes.container(classes=["pydrake-system"])
        container += only_html
        container += system_table_for_non_html(spec)
        return [container]


class _NonHtml(nodes.General, nodes.Element):
    """The table form, dropped by the HTML builder (which shows the diagram)."""


def system_table_for_non_html(spec: dict[str, object]) -> _NonHtml:
    node = _NonHtml()
    node += system_table(spec)
    return node


def _skip(self, node):
    raise nodes.SkipNode


def _visit_passthrough(self, node):
    pass


def _depart_passthrough(self, node):
    pass


def setup(app: Sphinx) -> dict[str, object]:
    app.add_directive("pydrake_system", PydrakeSystemDirective)
    app.add_node(
        _NonHtml,
        html=(_skip, None),
        latex=(_visit_passthrough, _depart_passthrough),
        text=(_visit_passthrough, _depart_passthrough),
        man=(_visit_passthrough, _depart_passthrough),
        texinfo=(_visit_passthrough, _depart_passthrough),
    )
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
