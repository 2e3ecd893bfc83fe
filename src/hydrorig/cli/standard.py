"""``hydrorig standard-test``: the thesis's standard test for every parameter set."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Optional

import typer
from rich.table import Table

from ..engine import SimulationError, simulate
from ..io import atomic_path
from ..params import DEFAULT_SET
from ..scenarios import load_scenario
from .common import cli_command, console, progress, user_errors


def run_standard_test(out: Path, sets: list[str], backpressure: str = "5.18 MPa") -> list[dict]:
    """Run standard-step with and without bypass for each set; write data, plots and metrics."""
    # the command's subsystem is imported when the command runs: the CLI's start (hydrorig --help) stays fast
    from ..analysis import has_limit_cycle, step_metrics
    from ..plotting.figures import plot_run

    rows: list[dict] = []
    out.mkdir(parents=True, exist_ok=True)
    with progress() as bar:
        task = bar.add_task("standard test", total=2 * len(sets))
        for name in sets:
            runs = []
            for by in (False, True):
                label = "with bypass" if by else "without bypass"
                sc = load_scenario(
                    "standard-step", {"bypass.enabled": by, "load.backpressure": backpressure}, params=name
                )
                try:
                    r = simulate(sc)
                except SimulationError as exc:
                    rows.append({"params": name, "bypass": by, "error": str(exc)})
                    bar.advance(task)
                    continue
                stem = f"standard-step_{name}_{'bypass' if by else 'nobypass'}"
                r.write_csv(out / f"{stem}.csv")
                r.write_parquet(out / f"{stem}.parquet")
                t0, w0, w1 = sc.command_times[1], sc.command_values[0], sc.command_values[1]
                w = r["motor_speed_rad_s"]
                m = step_metrics(r.t, w, t0, final_window=(t0 + 1.0, sc.duration), initial=w0)
                lc = has_limit_cycle(r.t, w, t0 + 1.0, sc.duration)
                peak = float(w[r.t >= t0].max())
                rows.append(
                    {
                        "params": name,
                        "bypass": by,
                        "rise_time_ms": m.rise_time * 1e3,
                        "percent_overshoot": m.percent_overshoot,
                        "steady_speed_rad_s": m.final,
                        "peak_rad_s": peak,
                        "overshoot_vs_command_pct": 100 * (peak - w1) / (w1 - w0),
                        "limit_cycle": bool(lc.flag),
                        "limit_cycle_Hz": lc.frequency if lc.flag else float("nan"),
                        "error": "",
                    }
                )
                runs.append((f"{name}, {label}", r))
                bar.advance(task)
            if runs:
                plot_run(
                    runs,
                    out / f"standard-step_{name}.png",
                    title=f"Standard test (Section 5.1.3): 40 -> 100 rad/s at 2 s, {backpressure} ({name})",
                )
    cols = [
        "params",
        "bypass",
        "rise_time_ms",
        "percent_overshoot",
        "steady_speed_rad_s",
        "peak_rad_s",
        "overshoot_vs_command_pct",
        "limit_cycle",
        "limit_cycle_Hz",
        "error",
    ]
    with atomic_path(out / "standard-test-metrics.csv") as tmp:
        with open(tmp, "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=cols)
            writer.writeheader()
            for row in rows:
                writer.writerow({c: row.get(c, "") for c in cols})
    return rows


@cli_command({"out": "dir"}, interrupted="stopped; its partial output in {out} was removed; rerun the same command")
def standard_cmd(
    out: Path = typer.Option(
        Path("out/standard-test"),
        "--out",
        "-o",
        help="folder to write the data, plots and "
        "metrics into (several files; created if missing; an existing file is refused)",
    ),
    params: Optional[list[str]] = typer.Option(
        None,
        "--params",
        help="parameter set(s), repeat the option "
        "(default: thesis-calibrated; --params thesis for Appendix C literally, "
        "--params thesis --params thesis-calibrated for both)",
    ),
    backpressure: str = typer.Option("5.18 MPa", help="RV2 backpressure"),
) -> None:
    """The thesis's standard test (step 40 -> 100 rad/s at 2 s, 5.18 MPa), with and without bypass."""
    sets = params or [DEFAULT_SET]
    console.print("parameter set" + ("s" if len(sets) > 1 else "") + ": [bold]" + ", ".join(sets) + "[/]")
    with user_errors():
        rows = run_standard_test(out, sets, backpressure)
    t = Table(title=f"standard test at {backpressure} (metrics of the motor speed; thesis Section 2.5 definitions)")
    for c in ("params", "bypass", "rise time (ms)", "overshoot (%)", "steady (rad/s)", "peak (rad/s)", "limit cycle"):
        t.add_column(c)
    for r in rows:
        if r.get("error"):
            t.add_row(r["params"], str(r["bypass"]), "-", "-", "-", "-", r["error"][:60])
            continue
        t.add_row(
            r["params"],
            "yes" if r["bypass"] else "no",
            f"{r['rise_time_ms']:.1f}",
            f"{r['percent_overshoot']:.1f}",
            f"{r['steady_speed_rad_s']:.2f}",
            f"{r['peak_rad_s']:.1f}",
            f"yes, {r['limit_cycle_Hz']:.1f} Hz" if r["limit_cycle"] else "no",
        )
    console.print(
        "overshoot and steady value follow Section 2.5 (relative to the mean after 1 s); "
        "with a limit cycle they describe the cycle, not a settled response"
    )
    console.print(t)
    console.print(f"wrote data, plots and standard-test-metrics.csv to {out}")
