"""``robocodraw draw PHOTO --out DIR``: the main job, photo to drawing."""

from __future__ import annotations

import time
from pathlib import Path

import click

from robocodraw.cli.limits import raise_limit_option, safety_limits
from robocodraw.cli.options import SECONDS, SEED, SIM_SPEED, WholeNumber
from robocodraw.cli.output import info
from robocodraw.cli.plan import SOLVER_NAMES
from robocodraw.errors import RobocodrawError

ROBOT_HELP = ("sim (simulated, default), urscript:FILE (write a URScript program), ur:IP (a real UR robot over RTDE) "
              "or grbl:PORT (a GRBL pen plotter, A4).")


@click.command()
@click.argument("photo", required=False, type=click.Path(path_type=Path))
@click.option("--out", "out_dir", required=True, type=click.Path(path_type=Path), help="Run folder for every intermediate and the result.")
@click.option("--robot", "robot", default="sim", show_default=True, help=ROBOT_HELP)
@click.option("--solver", default=None, help="Path planner (see 'robocodraw plan --help'); default: the best.")
@click.option("--shading/--no-shading", default=False, show_default=True,
              help="Also hatch dark clothes, as a layer of their own (the hair is always drawn along its own flow).")
@click.option("--no-align", is_flag=True, help="Use the whole photo instead of detecting and aligning the face (implies --paper-lines).")
@click.option("--paper-lines", is_flag=True, help="The paper's line stage: the avatar's traced contours as they are, not the part-aware portrait.")
@click.option("--avatar", "use_avatar", is_flag=True,
              help="Make the AvatarGAN avatar and let it shape the parts (default: the photo's own lines, no avatar).")
@click.option("--compare", is_flag=True,
              help="Also plan with greedy and price the stop-and-go motion of earlier versions (summary.json: compared).")
@click.option("--camera", type=WholeNumber(0, 99), default=None, help="Take the photo from webcam N (with a countdown) instead of a file.")
@click.option("--seed", type=SEED, default=0, show_default=True, help="Planner seed.")
@click.option("--time-limit", type=SECONDS, default=None, help="Planner time limit in seconds.")
@click.option("--board", "board_file", type=click.Path(path_type=Path), default=None, help="Board TOML file (default: built-in board).")
@click.option("--speed", type=SIM_SPEED, default=0.0, show_default=True, help="Simulator speed: 1 real time, 0 as fast as possible.")
@click.option("--gif", is_flag=True, help="The simulator also writes drawing.gif, the animation of the pen (about 1 s more).")
@click.option("--model", type=click.Path(path_type=Path), default=None, help="AvatarGAN model folder (default: the shipped model).")
@click.option("--resume", is_flag=True, help="Continue an interrupted run in DIR: finished stages and strokes are kept.")
@click.option("--yes", is_flag=True, help="Do not ask before a real robot moves.")
@click.option("--plotter", type=click.Choice(("grbl", "axidraw")), default=None,
              help="Also estimate the time on this pen plotter (A4) in summary.json; grbl by default with --robot grbl:PORT.")
@raise_limit_option
def draw(photo: Path | None, out_dir: Path, robot: str, solver: str | None, shading: bool, no_align: bool, paper_lines: bool,
         use_avatar: bool, compare: bool, camera: int | None,
         seed: int, time_limit: float | None, board_file: Path | None, speed: float, gif: bool, model: Path | None, resume: bool,
         yes: bool, plotter: str | None, raise_limit: tuple[tuple[str, float], ...]) -> None:
    """Photo -> aligned face -> lines -> strokes -> plan -> drawing.

    By default the drawing is made part by part (jaw, eyes, brows, nose, mouth, hair outline,
    neck) from the face's landmarks, and the photo's own lines add what makes it the person's: the
    hair and its flow, a beard, glasses, clothes, an open mouth's teeth, within a drawing-time
    budget. --avatar lets the AvatarGAN avatar shape the parts; --paper-lines draws the avatar's
    contours as the paper does.

    Writes into DIR: photo.png, face.png, face.json (landmarks), person.png (silhouette), avatar.png (with --avatar or
    --paper-lines), contours.png, strokes.json, sketch.svg,
    preview.png, plan.json, plan.svg, program.urscript, job.json, drawing.png (simulator; drawing.gif with --gif),
    report.png (the whole pipeline in one picture) and summary.json (time of each stage, strokes,
    lifts, estimated drawing time for greedy and for the chosen solver).
    """
    from robocodraw.cli.robot import execute_job
    from robocodraw.pipeline.draw import DrawConfig, draw_photo

    start = time.perf_counter()
    if (photo is None) == (camera is None):
        raise RobocodrawError("give either a PHOTO file or --camera N")
    if solver is not None and solver not in SOLVER_NAMES:
        raise RobocodrawError(f"unknown solver '{solver}': use one of {', '.join(SOLVER_NAMES)}")
    from robocodraw.robot.spec import robot_kind

    limits = safety_limits(raise_limit, robot_kind(robot)[0].is_plotter)  # refuse a bad --robot before any work
    if camera is not None:
        from robocodraw.pipeline.camera import capture_photo

        image = capture_photo(camera, say=info)
    else:
        from robocodraw.images import load_rgb

        image = load_rgb(photo)
    config = DrawConfig(robot=robot, solver=solver, shading=shading, align=not no_align, parts=not paper_lines, avatar=use_avatar, compare=compare,
                        seed=seed, time_limit=time_limit,
                        board=board_file, speed=speed, gif=gif, yes=yes, model=model, plotter=plotter, limits=limits)
    result = draw_photo(image, out_dir, config=config, resume=resume, say=info, execute=execute_job)
    summary = result.summary
    info(f"done in {time.perf_counter() - start:.1f} s ({summary['compute_s']:.2f} s of computation): "
         f"see {out_dir / 'report.png'} and {out_dir / 'summary.json'}")
