"""``robocodraw bench paper``: rerun the paper's experiments and write ``docs/reproduction.md``."""

from __future__ import annotations

from pathlib import Path

import click

from robocodraw.cli.options import SECONDS, WholeNumber
from robocodraw.cli.output import info
from robocodraw.errors import RobocodrawError

SHARED_FACES = Path("../shared/data/faces")
CYCLEGAN_RUN = Path("runs/cyclegan-small")


@click.group()
def bench() -> None:
    """Benchmarks that write reports."""


@bench.command("paper")
@click.option("--faces", type=click.Path(path_type=Path), default=None,
              help=f"Face photos; the model's held-out people are used (default: {SHARED_FACES} if present).")
@click.option("--model", type=click.Path(path_type=Path), default=None, help="AvatarGAN model or run folder (default: shipped).")
@click.option("--cyclegan", type=click.Path(path_type=Path), default=None,
              help=f"CycleGAN model or run folder for Table 1 (default: {CYCLEGAN_RUN} if present).")
@click.option("--avatars", type=click.Path(path_type=Path), default=None,
              help="Avatars not used in training, for Table 1 (default: render fresh ones).")
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), default=Path("docs/reproduction.md"), show_default=True)
@click.option("--trials", type=WholeNumber(1, 1000), default=10, show_default=True, help="Seeds per group for RKGA and LKH.")
@click.option("--exact-time-limit", type=SECONDS, default=60.0, show_default=True, help="Seconds for the exact MILP per group.")
@click.option("--quick", is_flag=True, help="Few photos, groups and trials: a smoke test in well under a minute.")
def paper(faces: Path | None, model: Path | None, cyclegan: Path | None, avatars: Path | None, out: Path, trials: int,
          exact_time_limit: float, quick: bool) -> None:
    """Table 1 (cycle losses), Table 2 (path optimisation) and timings, next to the paper's numbers."""
    import sys

    from robocodraw.evaluation.reproduction import PaperConfig, run_paper, write_reproduction

    if faces is None:
        if not SHARED_FACES.is_dir():
            raise RobocodrawError(f"--faces DIR is required ({SHARED_FACES} is not here)")
        faces = SHARED_FACES
    if cyclegan is None and CYCLEGAN_RUN.is_dir():
        cyclegan = CYCLEGAN_RUN
    if cyclegan is None:
        info("no CycleGAN model (--cyclegan PATH): Table 1 reports that row missing")
    config = PaperConfig(faces=faces, model=model, cyclegan=cyclegan, avatars=avatars, trials=trials,
                         exact_time_limit=exact_time_limit)
    if quick:
        config = config.quick()
    rep = run_paper(config, say=info, quick=quick, command=" ".join(["robocodraw", *sys.argv[1:]]))
    write_reproduction(out, rep)
    info(f"wrote {out} and {out.with_suffix('.json')} in {rep.seconds:.0f} s")
