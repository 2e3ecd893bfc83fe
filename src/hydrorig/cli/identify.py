"""``hydrorig identify``: model parameters from test data (Appendices A, B.4, D.2).

Each subcommand takes rig logs (CSV or NI TDMS; ``--map FIELD=COLUMN[unit]`` says where each
signal is) or, with ``--simulate``, makes the test data on the virtual rig first (``--params``
the set to make it with, ``--set`` overrides, ``--data-out`` to keep the CSV logs), identifies
the parameters, prints them with their 95 % intervals, and writes a TOML fragment (``--out``)
and a fit-versus-data figure (``--figure``, default beside the fragment).

Raw transducer logs: ``--sensors FILE`` (repeatable) loads the ``[sensors.KIND]`` fragments of
``hydrorig identify sensor KIND ... --out FILE``, and ``--map FIELD=COLUMN[V]@KIND`` reads a
column of volts through the calibration of KIND (e.g. ``--map angle=RVIT[V]@angle``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer
from rich.table import Table

from ..io import atomic_write_text
from ..params import load
from .common import cli_command, console, parse_sets, progress, user_errors

app = typer.Typer(
    help="Identify model parameters from test data: swashplate friction, pressure torques, "
    "motor friction, sensor calibrations.",
    no_args_is_help=True,
)

FILES = typer.Argument(None, help="rig logs (CSV or TDMS); none with --simulate")
MAP = typer.Option(
    None,
    "--map",
    "-m",
    help="FIELD=COLUMN\\[unit]*factor or FIELD=COLUMN\\[V]@KIND (through the --sensors "
    "calibration of KIND), repeatable (e.g. angle=RVIT\\[deg], angle=RVIT\\[V]@angle)",
)
SENSORS = typer.Option(
    None,
    "--sensors",
    help="\\[sensors.KIND] fragment of 'hydrorig identify sensor' for the @KIND items of --map, repeatable",
)
OUT = typer.Option(None, "--out", "-o", help="TOML fragment file to write (one file; an existing folder is refused)")
FIG = typer.Option(
    None,
    "--figure",
    help="fit-versus-data PNG file (default: beside --out, with .png; one file; an existing folder is refused)",
)
SIM = typer.Option(False, "--simulate", help="make the test data on the virtual rig first")
PARAMS = typer.Option("thesis", "--params", help="set the virtual rig runs with (--simulate)")
SETS = typer.Option(
    None, "--set", help='KEY=VALUE overrides of that set (--simulate), e.g. swashplate.coulomb="0.4 N*m"'
)
DATA_OUT = typer.Option(
    None,
    "--data-out",
    help="folder for the simulated logs (several CSV files; created if missing; an existing file is refused)",
)
SEED = typer.Option(0, "--seed", help="seed of the simulated sensor noise")
NOISE = typer.Option(1.0, "--noise", help="sensor scatter relative to Appendix A (0: ideal sensors)")
BASE = typer.Option("thesis", "--base", help="\\[meta] base of the fragment ('' for none)")


def _default_figure(kw: dict) -> list:
    """The figure path derived from --out (checked like the given ones)."""
    if kw.get("figure") is None and kw.get("out") is not None:
        return [(Path(kw["out"]).with_suffix(".png"), "file", "--figure")]
    return []


#: the output rule of every identify command
OUTPUTS = cli_command(
    {"out": "file", "figure": "file", "data_out": "dir"},
    extra=_default_figure,
    examples={"out": "fragment.toml", "figure": "fit.png"},
    interrupted="stopped; nothing was written; rerun the same command",
)


def _figure(fig: Optional[Path], out: Optional[Path], stem: str) -> Optional[Path]:
    if fig is not None:
        return fig
    return out.with_suffix(".png") if out is not None else None


def _show(ident, title: str) -> None:
    t = Table(title=f"{title} ({ident.thesis})")
    for c in ("parameter", "key", "value", "95 % interval", "note"):
        t.add_column(c)
    for e in ident.estimates.values():
        u = e.display or e.unit
        ci = f"{e.shown(e.lo):.5g} to {e.shown(e.hi):.5g}" if e.stderr > 0 else "-"
        t.add_row(e.symbol or e.name, e.key or "-", f"{e.shown():.5g} {u}", ci, e.note)
    console.print(t)
    for n in ident.notes:
        console.print(f"note: {n}")


def _finish(ident, out: Optional[Path], base: str, title: str) -> None:
    _show(ident, title)
    if out is not None:
        ident.write(out, base=base or None)
        console.print(f"wrote {out}" + (f" and {ident.figure}" if ident.figure else ""))
    elif ident.figure:
        console.print(f"wrote {ident.figure}")


def _make(what: str, fn, params: str, sets, seed: int, noise: float, data_out: Optional[Path], **kw):
    # the command's subsystem is imported when the command runs: the CLI's start (hydrorig --help) stays fast
    from ..identify import (
        Measurement,
    )

    with progress() as bar:
        task = bar.add_task(f"virtual rig: {what}", total=None)
        logs = fn(
            params,
            measurement=Measurement(seed=seed, scale=noise),
            overrides=parse_sets(sets) or None,
            out_dir=data_out,
            **kw,
        )
        bar.update(task, total=1, completed=1)
    return logs


def _read(files, fields, mapping, optional=(), sensors=None):
    """Logs from files through ``--map``; ``sensors``: the ``--sensors`` fragment paths."""
    from ..identify import (
        load_sensor_calibrations,
    )
    from ..identify._data import as_logs

    cal = load_sensor_calibrations(sensors) if sensors else None
    with progress() as bar:
        task = bar.add_task("reading logs", total=len(files))
        logs = []
        for f in files:
            logs += as_logs(f, fields, mapping, optional=optional, sensors=cal)
            bar.advance(task)
    return logs


def _need(files, simulate: bool) -> None:
    if not files and not simulate:
        raise typer.BadParameter("give the rig logs (FILE ...) or --simulate to make them on the virtual rig")


@app.command("swashplate-friction")
@OUTPUTS
def friction_cmd(
    files: Optional[list[Path]] = FILES,
    map: Optional[list[str]] = MAP,
    sensors: Optional[list[Path]] = SENSORS,
    out: Optional[Path] = OUT,
    figure: Optional[Path] = FIG,
    simulate: bool = SIM,
    params: str = PARAMS,
    set: Optional[list[str]] = SETS,
    data_out: Optional[Path] = DATA_OUT,
    seed: int = SEED,
    noise: float = NOISE,
    base: str = BASE,
    speeds: str = typer.Option("2,5,10,20,40", help="ramp speeds (deg/s) of the simulated test"),
    window: str = typer.Option("4,16", help="angle window (deg) used for Eq B.20"),
) -> None:
    """T_fc and B_p from forward/backward ramps at several speeds (Appendix B.4.1, Eq B.20)."""
    from ..identify import (
        FRICTION_FIELDS,
        friction_test,
        identify_swashplate_friction,
    )

    _need(files, simulate)
    with user_errors():
        logs = (
            _make(
                "friction ramps",
                friction_test,
                params,
                set,
                seed,
                noise,
                data_out,
                speeds=[float(s) for s in speeds.split(",")],
            )
            if simulate
            else []
        )
        logs += _read(files or [], FRICTION_FIELDS, map, sensors=sensors)
        lo, hi = (float(x) for x in window.split(","))
        ident = identify_swashplate_friction(logs, window=(lo, hi), figure=_figure(figure, out, "friction"))
    _finish(ident, out, base, "Swashplate friction")


@app.command("pressure-torque")
@OUTPUTS
def pressure_cmd(
    files: Optional[list[Path]] = FILES,
    map: Optional[list[str]] = MAP,
    sensors: Optional[list[Path]] = SENSORS,
    out: Optional[Path] = OUT,
    figure: Optional[Path] = FIG,
    simulate: bool = SIM,
    params: str = PARAMS,
    set: Optional[list[str]] = SETS,
    data_out: Optional[Path] = DATA_OUT,
    seed: int = SEED,
    noise: float = NOISE,
    base: str = BASE,
    friction: Optional[Path] = typer.Option(
        None, help="fragment of swashplate-friction (default: Appendix C's T_fc 0.36, B_p 0.28)"
    ),
    min_pressure: float = typer.Option(0.0, help="leave out points below this pressure (MPa)"),
) -> None:
    """S_1, S_2, K_p1, K_p2 from 1 deg/s ramps at relief settings 0-7.6 MPa (Appendix B.4.2, Eqs B.21-B.23)."""
    from ..identify import (
        FRICTION_FIELDS,
        fragment_overrides,
        identify_pressure_torque,
        pressure_torque_test,
    )

    _need(files, simulate)
    with user_errors():
        # the friction subtracted from the drive torque: Appendix C's (the literal set's), or a fragment's
        p = load("thesis")
        if friction is not None:
            p = p.derive(fragment_overrides(friction))
        fr = (p["swashplate.coulomb"], p["swashplate.viscous"] + p["dc_motor.viscous"])
        logs = _make("pressure ramps", pressure_torque_test, params, set, seed, noise, data_out) if simulate else []
        logs += _read(files or [], FRICTION_FIELDS, map, sensors=sensors)
        ident = identify_pressure_torque(
            logs, friction=fr, min_pressure=min_pressure * 1e6, figure=_figure(figure, out, "pressure-torque")
        )
    _finish(ident, out, base, "Pressure and rotation torques")


@app.command("motor-friction")
@OUTPUTS
def motor_cmd(
    files: Optional[list[Path]] = FILES,
    map: Optional[list[str]] = MAP,
    sensors: Optional[list[Path]] = SENSORS,
    out: Optional[Path] = OUT,
    figure: Optional[Path] = FIG,
    simulate: bool = SIM,
    params: str = PARAMS,
    set: Optional[list[str]] = SETS,
    data_out: Optional[Path] = DATA_OUT,
    seed: int = SEED,
    noise: float = NOISE,
    base: str = BASE,
    displacement: float = typer.Option(2.38e-6, help="motor displacement D_m (m^3/rad)"),
    cycles: int = typer.Option(3, help="open/close cycles of the simulated test (step 6)"),
) -> None:
    """T_sm, T_fm and B_m from the needle-valve pressure-speed test with hysteresis (Section D.2, Figure D.3)."""
    from ..identify import (
        MOTOR_FIELDS,
        identify_motor_friction,
        motor_friction_test,
    )

    _need(files, simulate)
    with user_errors():
        logs = (
            _make("needle-valve test", motor_friction_test, params, set, seed, noise, data_out, cycles=cycles)
            if simulate
            else []
        )
        logs += _read(files or [], MOTOR_FIELDS, map, optional=("opening",), sensors=sensors)
        ident = identify_motor_friction(logs, displacement=displacement, figure=_figure(figure, out, "motor-friction"))
    _finish(ident, out, base, "Hydraulic motor friction")


@app.command("sensor")
@OUTPUTS
def sensor_cmd(
    kind: str = typer.Argument(
        ..., help="daq-input, daq-output, angle, pressure, tachometer, flowmeter, current, torque-constant"
    ),
    files: Optional[list[Path]] = FILES,
    map: Optional[list[str]] = MAP,
    sensors: Optional[list[Path]] = SENSORS,
    out: Optional[Path] = OUT,
    figure: Optional[Path] = FIG,
    simulate: bool = SIM,
    seed: int = SEED,
    noise: float = NOISE,
    data_out: Optional[Path] = DATA_OUT,
    v_fs: float = typer.Option(10.0, "--vfs", help="flow meter full-scale voltage V_fs (Eq A.1)"),
) -> None:
    """Calibration line with its error band, or the flow meter's Eq A.1 (Appendix A)."""
    from ..identify import (
        SENSOR_KINDS,
        identify_sensor,
        sensor_calibration_test,
        sensor_fragment,
    )
    from ..identify.sensors import CAL_FIELDS

    _need(files, simulate)
    if kind not in SENSOR_KINDS:
        raise typer.BadParameter(f"unknown sensor {kind!r}; one of {', '.join(SENSOR_KINDS)}")
    with user_errors():
        logs = sensor_calibration_test(kind, seed=seed, noise=noise, out_dir=data_out) if simulate else []
        logs += _read(files or [], CAL_FIELDS, map, sensors=sensors)
        ident = identify_sensor(logs, kind, v_fs=v_fs, figure=_figure(figure, out, "sensor"))
    _show(ident, f"Calibration: {SENSOR_KINDS[kind].what}")
    if out is not None:
        atomic_write_text(out, sensor_fragment(ident))
        console.print(f"wrote {out}" + (f" and {ident.figure}" if ident.figure else ""))
