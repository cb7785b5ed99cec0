"""``python -m drake_snake.bench``: the same as ``drake-snake bench``."""

import sys

from drake_snake.bench.command import main

sys.exit(main())
