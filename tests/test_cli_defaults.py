"""Every command-line default is the library's default: a flag left out behaves as a Python caller's default."""

from __future__ import annotations

import dataclasses

import click
import pytest

from robocodraw.booth import BoothConfig
from robocodraw.cli.main import cli
from robocodraw.contours import CentreLineConfig, ETFConfig, FDoGConfig, HatchConfig, XDoGConfig
from robocodraw.pipeline.draw import DrawConfig
from robocodraw.planning import PlanConfig
from robocodraw.robot.export import GcodeSettings, PageLayout
from robocodraw.strokes import StrokeConfig

#: command -> (config class, {option name: field name} where they differ, {option: field it negates}); None in
#: the last place: only the renamed options set that class (``--min-length`` is the stroke stage's, not the centre lines').
CONFIGS = {
    "draw": [(DrawConfig, {}, {"no_align": "align", "paper_lines": "parts"})],
    "plan": [(PlanConfig, {}, {})],
    "serve": [(BoothConfig, {"runs_dir": "runs", "board_file": "board"}, {})],
    "sketch": [(FDoGConfig, {}, {}), (ETFConfig, {"etf_radius": "radius", "etf_passes": "passes"}, {}),
               (XDoGConfig, {"xdog_epsilon": "epsilon"}, {}), (HatchConfig, {"hatch_spacing": "spacing", "hatch_threshold": "dark_threshold"}, {}),
               (StrokeConfig, {}, {}), (CentreLineConfig, {"centre_width": "max_width"}, None)],
    "estimate": [(PageLayout, {}, {})],
    "export": [(PageLayout, {}, {}), (GcodeSettings, {"dwell": "dwell_s"}, {})],
}


def _compared(command: str) -> list[tuple[str, object, str, object]]:
    """(option, its default, field, the field's default) for every option of ``command`` that sets a config field."""
    context = click.Context(cli)
    params = {p.name: p for p in cli.get_command(context, command).params if isinstance(p, click.Option)}
    rows = []
    for cls, renamed, negated in CONFIGS[command]:
        fields = {f.name: f for f in dataclasses.fields(cls)}
        for name, option in params.items():
            if negated is None and name not in renamed:
                continue
            field = (negated or {}).get(name) or renamed.get(name, name)
            if field not in fields or fields[field].default is dataclasses.MISSING:
                continue
            default = option.get_default(context)
            rows.append((name, (not default) if name in (negated or {}) else default, field, fields[field].default))
    return rows


@pytest.mark.parametrize("command", sorted(CONFIGS))
def test_command_line_defaults_are_the_dataclass_defaults(command):
    rows = _compared(command)
    assert len(rows) >= 2, f"{command}: too few options matched their config, check the table"
    differing = [f"--{o.replace('_', '-')} {d!r} but {f} = {fd!r}" for o, d, f, fd in rows
                 if not (d == fd or (isinstance(fd, float) and d is not None and float(d) == fd))]
    assert differing == []


def test_the_draw_command_builds_the_default_config(monkeypatch, tmp_path):
    """Beyond the field defaults: ``robocodraw draw PHOTO --out DIR`` passes ``DrawConfig()``."""
    from click.testing import CliRunner

    import robocodraw.pipeline.draw as draw_module

    seen = {}

    def capture(photo, out_dir, *, config, **_):
        seen["config"] = config
        raise draw_module.RobocodrawError("stopped by the test")

    monkeypatch.setattr(draw_module, "draw_photo", capture)
    photo = tmp_path / "photo.png"
    import numpy as np

    from robocodraw.images import save_gray

    save_gray(photo, np.full((32, 32), 200, np.uint8))
    result = CliRunner().invoke(cli, ["draw", str(photo), "--out", str(tmp_path / "run")])
    assert result.exit_code == 2, result.output
    assert seen["config"] == DrawConfig()


def test_every_command_summary_is_its_whole_first_sentence():
    """``robocodraw --help`` lists each command by its first sentence: none is cut at an abbreviation's dot."""
    import click

    from robocodraw.cli.main import cli

    ctx = click.Context(cli)
    cut = []
    for name in cli.list_commands(ctx):
        command = cli.get_command(ctx, name)
        paragraph = " ".join((command.help or "").strip().split("\n\n")[0].split())
        if command.get_short_help_str(limit=500).rstrip(".") != paragraph.rstrip("."):
            cut.append(name)
    assert cut == []
