"""``robocodraw eval-portrait``: does the drawing draw every facial feature, once and smoothly?"""

from __future__ import annotations

from pathlib import Path

import click

from robocodraw.cli.output import info, progress_bar


@click.command("eval-portrait")
@click.option("--faces", type=click.Path(path_type=Path), required=True, help="Face photos (.tem landmarks used where present).")
@click.option("--model", type=click.Path(path_type=Path), default=None, help="Model or run folder (default: shipped).")
@click.option("--avatars", type=click.Path(path_type=Path), default=None, help="Avataaars renders not used in training (style reference, Table 1).")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=Path("eval-portrait"), show_default=True)
@click.option("--all-people", is_flag=True, help="Score every photo, not only the model's held-out people.")
@click.option("--rows", type=click.IntRange(1), default=8, show_default=True, help="Faces in the figure.")
@click.option("--soft", "soft_side", type=click.IntRange(32, 4096), default=None,
              help="Judge soft, low-resolution photos: each one's longer side taken down to this many pixels and blurred.")
def eval_portrait_command(faces: Path, model: Path | None, avatars: Path | None, out: Path, all_people: bool, rows: int,
                          soft_side: int | None) -> None:
    """Readability, likeness, feature coverage, cleanliness and avatar style of the drawings of held-out faces.

    Each drawing's strokes alone are shown to dlib's face detector and 68-point model (which
    the pipeline does not use), beside the paper's line stage and a sketch of the aligned photo.
    """
    from robocodraw.evaluation.portrait_report import evaluate_portraits, format_report

    with progress_bar("faces", None) as update:
        report = evaluate_portraits(faces, out, model=model, avatars=avatars, all_people=all_people, rows=rows,
                                    soft_side=soft_side, progress=update)
    info(format_report(report))
    info(f"wrote {out / 'portrait.json'}, {out / 'portrait.png'} and blind matching sheets in {out / 'sheets'} "
         "(keys apart; score answers with `robocodraw score-sheet KEY ANSWERS`)")


@click.command("score-sheet")
@click.argument("key", type=click.Path(path_type=Path))
@click.argument("answers", type=click.Path(path_type=Path))
def score_sheet_command(key: Path, answers: Path) -> None:
    """Score a blind matching sheet: ANSWERS (one 'NUMBER LETTER' per line) against its KEY (NAME-key.json).

    The sheets (drawings numbered, their photos lettered in a shuffled order) are written by
    eval-portrait and benchmarks/likeness.py, the paper's user study as a tool.
    """
    from robocodraw.evaluation.matching import score_answers

    correct, total = score_answers(key, answers)
    info(f"{correct} of {total} matched ({correct / total:.0%})")
