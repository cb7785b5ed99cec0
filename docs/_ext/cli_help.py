"""Sphinx extension: ``.. drake_snake_cli_help::`` prints ``drake-snake --help`` and every
subcommand's help, as the installed command prints it, into the page."""

from __future__ import annotations

import contextlib
import io

from docutils import nodes
from docutils.parsers.rst import Directive
from sphinx.application import Sphinx


def _help(argv: list[str]) -> str:
    """What ``drake-snake ARGV`` prints (argv ends in ``--help``)."""
    from drake_snake import cli

    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.suppress(SystemExit):
        cli.main(argv)
    return out.getvalue().rstrip()


class CliHelpDirective(Directive):
    """One section per command: ``drake-snake --help``, then each subcommand's."""

    has_content = False

    def run(self) -> list[nodes.Node]:
        result: list[nodes.Node] = []
        for argv in (["--help"], *([c, "--help"] for c in SUBCOMMANDS)):
            text = _help(argv)
            if not text:
                raise self.error(f"drake-snake {' '.join(argv)} printed nothing")
            title = "drake-snake " + " ".join(argv[:-1]) if argv[:-1] else "drake-snake"
            section = nodes.section(ids=[nodes.make_id("cli " + title)])
            section += nodes.title(text=title)
            section += nodes.literal_block(text, text)
            result.append(section)
        return result


#: the subcommands of the drake-snake command, in the order of its help
SUBCOMMANDS = ("demo", "solve", "run", "reach", "bench")


def setup(app: Sphinx) -> dict[str, object]:
    app.add_directive("drake_snake_cli_help", CliHelpDirective)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
