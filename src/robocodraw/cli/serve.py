"""``robocodraw serve``: the booth's web page (see :mod:`robocodraw.booth`)."""

from __future__ import annotations

import secrets
from pathlib import Path

import click

from robocodraw.cli.limits import raise_limit_option, safety_limits
from robocodraw.cli.options import SIM_SPEED, FiniteFloat, WholeNumber
from robocodraw.cli.output import info
from robocodraw.errors import RobocodrawError

LOCAL_HOSTS = ("127.0.0.1", "localhost")


@click.command("serve")
@click.option("--robot", "robots", multiple=True, default=("sim",), show_default=True,
              help="sim (simulated), urscript:FILE, ur:IP (a real UR robot) or grbl:PORT (a plotter); give it once per robot "
                   "(visitors go to the next free one; plotters only with plotters).")
@click.option("--board", "board_file", type=click.Path(path_type=Path), default=None, help="Board TOML file (default: built-in board).")
@click.option("--host", default="127.0.0.1", show_default=True, help="Address to listen on; another than this machine needs --token.")
@click.option("--port", default=8000, show_default=True, type=WholeNumber(1, 65535), help="Port to listen on.")
@click.option("--runs", "runs_dir", default=Path("booth-runs"), show_default=True, type=click.Path(path_type=Path),
              help="Folder of the run folders, one per visitor.")
@click.option("--token", default=None, help="Operator token (default: a new one, printed at start).")
@click.option("--speed", default=1.0, show_default=True, type=SIM_SPEED, help="Simulator speed: 1 real time, 5 five times faster.")
@click.option("--hold", is_flag=True, help="Each drawing waits for the operator's Start (to change the paper); always so with ur:IP and grbl:PORT.")
@click.option("--max-upload-mb", default=12.0, show_default=True, type=FiniteFloat(0.0, 100.0, low_open=True), help="Largest photo upload accepted.")
@click.option("--tls-cert", type=click.Path(path_type=Path), default=None,
              help="PEM certificate: serve HTTPS (a camera on another machine needs it); with --tls-key.")
@click.option("--tls-key", type=click.Path(path_type=Path), default=None, help="PEM private key of --tls-cert.")
@raise_limit_option
def serve(robots: tuple[str, ...], board_file: Path | None, host: str, port: int, runs_dir: Path, token: str | None, speed: float,
          hold: bool, max_upload_mb: float, tls_cert: Path | None, tls_key: Path | None,
          raise_limit: tuple[tuple[str, float], ...]) -> None:
    """Serve the booth: visitors take their photo in the browser and watch the robot draw it."""
    import uvicorn

    from robocodraw.booth import Booth, BoothConfig
    from robocodraw.booth.app import create_app
    from robocodraw.robot.spec import check_robot

    local = host in LOCAL_HOSTS
    if not local and not token:
        raise RobocodrawError(f"listening on {host} lets other machines in: give an operator --token (12 characters or more)")
    if token is not None and len(token) < 12:
        raise RobocodrawError("--token must have 12 characters or more")
    tls = tls_files(tls_cert, tls_key)
    kinds = [check_robot(robot)[0] for robot in robots]  # addresses and extras checked before the booth opens
    limits = safety_limits(raise_limit, kinds[0].is_plotter)
    config = BoothConfig(runs=runs_dir, robots=tuple(robots), board=board_file, speed=speed, hold=hold,
                         max_upload_bytes=int(max_upload_mb * 2**20), limits=limits)
    booth = Booth(config)
    given = token is not None
    token = token or secrets.token_urlsafe(18)
    app = create_app(booth, token, allowed_hosts=list(LOCAL_HOSTS) if local else None)
    where = f"{'https' if tls else 'http'}://{host}:{port}/"
    info(f"booth: {where} ({'robot' if len(robots) == 1 else 'robots'} {', '.join(robots)}, runs in {runs_dir})")
    info(f"operator: {where}#operator" + ("" if given else f"={token}   (operator token {token})"))
    if not local and not tls:
        info("note: browsers on other machines allow the camera over HTTPS only (--tls-cert, --tls-key); "
             "without it their visitors use the upload button")
    uvicorn.run(app, host=host, port=port, log_level="warning", timeout_graceful_shutdown=2,
                ssl_certfile=tls[0] if tls else None, ssl_keyfile=tls[1] if tls else None)


def tls_files(cert: Path | None, key: Path | None) -> tuple[str, str] | None:
    """The checked (certificate, key) pair, or None for plain HTTP."""
    import ssl

    if cert is None and key is None:
        return None
    if cert is None or key is None:
        raise RobocodrawError("HTTPS needs both --tls-cert and --tls-key")
    context = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
    try:
        context.load_cert_chain(cert, key)
    except FileNotFoundError as exc:
        raise RobocodrawError(f"cannot read {exc.filename or cert}: no such file") from None
    except (ssl.SSLError, OSError) as exc:
        raise RobocodrawError(f"--tls-cert {cert} / --tls-key {key}: not a matching PEM certificate and key ({exc.__class__.__name__})") from None
    return str(cert), str(key)
