"""``hydrorig simulate``: run one scenario and write its data and plot."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .common import console, parse_sets, user_errors


def simulate_cmd(
    scenario: str = typer.Argument(..., help="shipped scenario name (see `hydrorig scenarios`) or a TOML file"),
    out: Path = typer.Option(Path("out"), "--out", "-o", help="output folder"),
    set_: Optional[list[str]] = typer.Option(None, "--set", help='override a field, units allowed: --set load.backpressure="6.9 MPa"'),
    params: Optional[str] = typer.Option(None, "--params", help="parameter set name or TOML file (replaces the scenario's)"),
    plot: bool = typer.Option(True, help="write a PNG plot"),
    parquet: bool = typer.Option(True, help="write Parquet beside the CSV"),
) -> None:
    """Run one scenario; write <name>.csv, <name>.parquet and <name>.png to OUT."""
    from ..analysis import step_metrics
    from ..engine import simulate
    from ..scenarios import load_scenario

    with user_errors():
        sc = load_scenario(scenario, parse_sets(set_), params=params)
        r = simulate(sc)
    out.mkdir(parents=True, exist_ok=True)
    stem = sc.name
    r.write_csv(out / f"{stem}.csv")
    if parquet:
        r.write_parquet(out / f"{stem}.parquet")
    if plot:
        r.plot(out / f"{stem}.png")
    console.print(f"wrote {out / stem}.csv" + (", .parquet" if parquet else "") + (", .png" if plot else ""))
    ts = sc.command_times
    if len(ts) > 1 and sc.circuit == "full" and sc.command_kind == "speed":
        m = step_metrics(r.t, r["motor_speed_rad_s"], ts[1], final=sc.command_values[1], initial=sc.command_values[0])
        console.print(f"motor speed: rise time {m.rise_time * 1e3:.1f} ms, overshoot {m.percent_overshoot:.1f} %, "
                      f"final {r['motor_speed_rad_s'][-1]:.2f} rad/s")
