"""``robocodraw bench paper``: the paper's experiments rerun on this machine, next to its numbers.

Three parts, each a plain function over plain inputs:

- :func:`table1`: mean L1 cycle-consistency losses of CycleGAN and AvatarGAN on held-out photos
  and avatars (the paper's Table 1);
- :func:`table2`: path-cost improvements over greedy of the planners on groups of avatars made
  from held-out photos and tiled into one image (the paper's Table 2), with LKH, the optimum (exact
  MILP) or a lower bound, and each plan's estimated drawing time;
- :func:`timings`: seconds per stage from photo to robot program in a warm process and for a cold
  ``robocodraw draw`` process (the paper: 9.9 s of computation, 43.2 s of drawing).

:func:`run_paper` runs all three and :func:`write_reproduction` writes the markdown report.
The experiments live in :mod:`.experiments`, the markdown in :mod:`.tables`, the figure in
:mod:`.figures`.
"""

from robocodraw.evaluation.reproduction.experiments import (
    PaperConfig,
    Reproduction,
    Table1,
    Table2,
    Timings,
    choose_groups,
    held_out,
    run_paper,
    table1,
    table2,
    tile,
    timings,
)
from robocodraw.evaluation.reproduction.figures import figure_path, group_figure
from robocodraw.evaluation.reproduction.tables import reproduction_markdown, write_reproduction

__all__ = [
    "PaperConfig",
    "Reproduction",
    "Table1",
    "Table2",
    "Timings",
    "choose_groups",
    "figure_path",
    "group_figure",
    "held_out",
    "reproduction_markdown",
    "run_paper",
    "table1",
    "table2",
    "tile",
    "timings",
    "write_reproduction",
]
