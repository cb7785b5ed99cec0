"""``drake-snake bench``: every method on the same targets, measured in one run.

Sections, each with fixed seeds (:mod:`drake_snake.bench.sets`):

- ``cold``: the headline; per mode, FK-random targets on the paper arm solved cold by
  SCFABRIK and by Drake IK + SNOPT, the same targets for both;
- ``path``: a smooth path of poses, each step warm-started from the previous solution;
- ``random``: cold pose targets, every method;
- ``pipe``: the built-in pipe scenarios tracked with :func:`drake_snake.track` (Alg. 4);
- ``table_iii`` / ``table_iv`` / ``roll_shapes``: the paper's Tables III and IV (§5.1,
  §5.3) and Figs. 16/18 (§5.4), with the paper's figures beside ours;
- ``scaling``: solve time against the module count;
- ``insertion``: follow-the-leader insertion on a base feed (:func:`drake_snake.insert`)
  per mode, beside published follow-the-leader figures.

Modules: :mod:`~drake_snake.bench.runner` (warm-up, timed loops, the arm sections),
:mod:`~drake_snake.bench.paper_sections`, :mod:`~drake_snake.bench.insertion_section`,
:mod:`~drake_snake.bench.stats`,
:mod:`~drake_snake.bench.report` (tables, JSON/CSV), :mod:`~drake_snake.bench.plots`,
:mod:`~drake_snake.bench.machine`, :mod:`~drake_snake.bench.command` (the CLI).
Success is ``IkResult.success`` at 0.01 mm / 0.01 deg. Shape figures (largest joint
angle, Eq. 6 variance) are over the successful solves only; times over all.
"""

from drake_snake.bench.command import build_parser, main

__all__ = ["build_parser", "main"]
