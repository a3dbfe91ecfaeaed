"""The twin drawing, rendered offscreen (EGL or OSMesa): the arm, the table, the board and the growing drawing."""

from __future__ import annotations

import shutil
import subprocess  # nosec B404
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

from robocodraw.errors import RobocodrawError
from robocodraw.twin.model import import_mujoco

#: Frame size, pixels, and frames per second of the video (the drawing in real time).
WIDTH_PX, HEIGHT_PX = 640, 480
FPS = 12
#: Ink on the board: drawn as segments at least this long, m, this wide, m.
INK_STEP_M = 0.002
INK_WIDTH_M = 0.0008
#: Room in the scene for ink segments.
MAX_GEOMS = 20000


def write_video(sim, path: Path) -> Path:
    """Render ``sim`` (a :class:`~robocodraw.twin.run.Simulation`) to ``path``: ``.gif`` with Pillow, ``.mp4`` with
    imageio-ffmpeg (the video extra) or else Debian's ``ffmpeg`` program.

    Raises
    ------
    RobocodrawError
        An unknown suffix, no offscreen OpenGL, or no MP4 encoder.
    """
    path = Path(path)
    if path.suffix.lower() not in (".gif", ".mp4"):
        raise RobocodrawError(f"the twin's video must be a .mp4 or .gif file, got {path.name}")
    frames = render_frames(sim)
    if path.suffix.lower() == ".gif":
        frames[0].save(path, save_all=True, append_images=frames[1:], duration=round(1000 / FPS), loop=0)
        return path
    _write_mp4(frames, path)
    return path


def render_frames(sim, fps: float = FPS) -> list[Image.Image]:
    """One frame every ``1 / fps`` s of the trace, the ink drawn so far on the board."""
    mujoco = import_mujoco()
    model, data, trace = sim.scene.model, sim.scene.data, sim.trace
    try:
        renderer = mujoco.Renderer(model, HEIGHT_PX, WIDTH_PX, max_geom=MAX_GEOMS)
    except Exception as exc:  # no GL: MuJoCo raises its own error types per backend
        raise RobocodrawError(f"offscreen rendering failed ({exc}); install Debian's libegl1 and libgl1-mesa-dri "
                              "(or libosmesa6 with MUJOCO_GL=osmesa)") from None
    camera = _camera(mujoco, sim.program.board)
    stride = max(1, round(1 / (fps * (trace.times[1] - trace.times[0])))) if len(trace.times) > 1 else 1
    ink = _ink_points(trace)
    frames = []
    for k in range(0, len(trace.times), stride):
        data.qpos[sim.scene.arm_qpos] = trace.q[k]
        mujoco.mj_forward(model, data)
        renderer.update_scene(data, camera)
        _add_ink(mujoco, renderer.scene, ink, k)
        frames.append(Image.fromarray(renderer.render()))
    renderer.close()
    return frames


def _camera(mujoco, board):
    camera = mujoco.MjvCamera()
    centre = board.to_base(np.array([[board.width_m / 2, board.height_m / 2, 0.0]]))[0]
    camera.lookat[:] = centre + np.array([0.0, 0.12, 0.12])  # between the board and the arm
    camera.distance, camera.azimuth, camera.elevation = 1.25, 70.0, -42.0  # from in front of the board, above
    return camera


def _ink_points(trace) -> list[tuple[int, np.ndarray, np.ndarray]]:
    """Segments ``(step, from, to)`` of the pen tip's path while it touched the board, about INK_STEP_M long."""
    segments = []
    last = None
    for k in np.flatnonzero(trace.pen_contact):
        point = trace.tip[k]
        if last is not None and last[0] == k - 1 or last is not None and np.linalg.norm(point - last[1]) < INK_STEP_M * 1.5:
            if np.linalg.norm(point - last[1]) >= INK_STEP_M or not trace.pen_contact[min(k + 1, len(trace.tip) - 1)]:
                segments.append((int(k), last[1], point))
                last = (k, point)
            else:
                last = (k, last[1])
        else:
            last = (k, point)
    return segments


def _add_ink(mujoco, scene, ink: list[tuple[int, np.ndarray, np.ndarray]], step: int) -> None:
    rgba = np.array([0.05, 0.05, 0.1, 1.0], dtype=np.float32)
    for k, a, b in ink:
        if k > step or scene.ngeom >= scene.maxgeom:
            break
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.eye(3).ravel(), rgba)
        mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, INK_WIDTH_M / 2, a + [0, 0, 0.0002], b + [0, 0, 0.0002])
        scene.ngeom += 1


def _write_mp4(frames: list[Image.Image], path: Path) -> None:
    try:
        import imageio.v2 as imageio
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        imageio = None
    if imageio is not None:
        with imageio.get_writer(path, fps=FPS, codec="libx264", quality=7, macro_block_size=2) as writer:
            for frame in frames:
                writer.append_data(np.asarray(frame))
        return
    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg is None:
        raise RobocodrawError("an MP4 needs imageio-ffmpeg (pip install 'robocodraw[video]') or Debian's ffmpeg; "
                              "or write a .gif")
    with tempfile.TemporaryDirectory() as tmp:
        for i, frame in enumerate(frames):
            frame.save(Path(tmp) / f"{i:05d}.png")
        subprocess.run([ffmpeg, "-loglevel", "error", "-y", "-framerate", str(FPS), "-i", str(Path(tmp) / "%05d.png"),  # nosec B603
                        "-pix_fmt", "yuv420p", str(path)], check=True)
