"""The pipe gauntlet tracked with drake_snake.track: ``drake-snake bench --pipes``.

    .venv/bin/python benchmarks/gauntlet_bench.py [--quick] [--out DIR] [--methods A,B]
        [--only P,Q] [--count N]

A thin wrapper: the section lives in drake_snake/bench/gauntlet_section.py; every
option of ``drake-snake bench`` is accepted (``--only 017_double_bend,helix`` or
``--count 10``: a subset of the pipes, for quick comparisons).
"""

from __future__ import annotations

import sys

from drake_snake.bench import main

if __name__ == "__main__":
    sys.exit(main(["--pipes", *sys.argv[1:]]))
