"""``hydrorig dashboard`` as a user drives it, in headless Chromium: change a field and the plot
and the metrics follow the model, pin a run, export it and re-run the exported files through
``hydrorig simulate``, type a bad value, and how long a slider change takes to redraw.

Skipped where Chromium (Debian ``chromium``) is not installed; ``.ci/run`` installs it.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import hydrorig as hr
from hydrorig.analysis.summary import summarize


def direct(**overrides):
    """The standard step simulated directly, with its Section 2.5 summary (the page's definitions)."""
    r = hr.simulate("standard-step", overrides=overrides)
    return r, summarize(r.t, r["motor_speed_rad_s"], 2.0)


def test_page_is_local_and_shows_the_first_run(dash):
    assert dash.run_no() >= 1
    speed = dash.data()
    r, s = direct()
    # min-max decimation keeps the extremes: the plotted peak is the simulated one
    assert max(speed) == pytest.approx(float(r["motor_speed_rad_s"].max()), abs=1e-12)
    assert len(speed) < r.t.size  # decimated data went to the page
    assert dash.metric("rise_time") == pytest.approx(s.rise_time, abs=1e-12)
    assert dash.page.locator("svg.hr-schematic").count() == 1
    assert dash.page.locator(".hr-valve").count() == 1
    assert dash.outside == []  # nothing fetched from outside the loopback server
    shots = os.environ.get("HYDRORIG_DASHBOARD_SHOTS")
    if shots:
        Path(shots).mkdir(parents=True, exist_ok=True)
        dash.page.screenshot(path=str(Path(shots) / "dashboard.png"), full_page=True)


def test_backpressure_moves_speed_and_rise_time_the_way_the_model_does(dash):
    before = dash.data()
    rt0 = dash.metric("rise_time")
    n = dash.set_and_wait("pressure", "9")
    after = dash.data()
    rt1 = dash.metric("rise_time")
    assert after != before
    r0, s0 = direct()
    r9, s9 = direct(**{"load.backpressure": "9.0 MPa"})
    assert rt0 == pytest.approx(s0.rise_time, abs=1e-12)
    assert rt1 == pytest.approx(s9.rise_time, abs=1e-12)
    # the model's direction: for this circuit a higher backpressure shortens the rise time
    assert s9.rise_time < s0.rise_time
    assert rt1 < rt0
    assert max(after) == pytest.approx(float(r9["motor_speed_rad_s"].max()), abs=1e-12)
    # the schematic shows the new end-of-run pressure
    p_end = r9["pump_pressure_Pa"][-1] / 1e6
    assert f"P = {p_end:.3g} MPa" in dash.page.locator("svg.hr-schematic .hr-v-pressure").first.text_content()
    assert n > 1


def test_bypass_off_and_on_changes_the_overshoot(dash):
    on = dash.metric("percent_overshoot")
    n = dash.run_no()
    dash.click(".hr-f-bypass input[type=checkbox]")
    n = dash.wait_run(n)
    off = dash.metric("percent_overshoot")
    _, s_on = direct()
    _, s_off = direct(**{"bypass.enabled": False})
    assert on == pytest.approx(s_on.percent_overshoot, abs=1e-9)
    assert off == pytest.approx(s_off.percent_overshoot, abs=1e-9)
    assert (off > on) == (s_off.percent_overshoot > s_on.percent_overshoot)
    assert abs(off - on) > 5.0
    assert "bypass off" in dash.page.locator("svg.hr-schematic .hr-v-valve-state").first.text_content()
    dash.click(".hr-f-bypass input[type=checkbox]")
    dash.wait_run(n)
    assert dash.metric("percent_overshoot") == pytest.approx(on, abs=1e-12)


def test_pin_keeps_a_grey_overlay(dash):
    assert dash.data("hr-pin") == []
    first = dash.data()
    dash.click(".hr-pin button")
    dash.page.wait_for_function(
        "() => Bokeh.documents[0].get_model_by_name('hr-pin').data.motor_speed_rad_s.length > 0", timeout=10_000
    )
    assert dash.data("hr-pin") == first
    dash.set_and_wait("pressure", "3")
    assert dash.data() != first
    assert dash.data("hr-pin") == first  # the pinned run stays
    assert dash.page.locator("[data-pinned='rise_time']").count() == 1
    color = dash.page.evaluate(
        "() => Bokeh.documents[0].get_model_by_name('hr-pinline-speed-motor_speed_rad_s').glyph.line_color"
    )
    assert (color.get("value") if isinstance(color, dict) else color) == "#b5b5b5"  # grey
    dash.click(".hr-unpin button")
    dash.page.wait_for_function(
        "() => Bokeh.documents[0].get_model_by_name('hr-pin').data.motor_speed_rad_s.length == 0", timeout=10_000
    )


def test_a_zoom_gets_full_resolution(dash):
    whole = dash.data("hr-src", "t")
    r, _ = direct()
    assert len(whole) < r.t.size / 4  # the whole record goes decimated
    plots = [c for c in dash.page.locator("canvas").all() if (c.bounding_box() or {}).get("width", 0) > 500]
    speed = plots[0]
    speed.scroll_into_view_if_needed()
    bb = speed.bounding_box()
    dash.page.mouse.move(bb["x"] + 0.3 * bb["width"], bb["y"] + 0.5 * bb["height"])
    for _ in range(10):
        dash.page.mouse.wheel(0, -240)  # the wheel zooms the time axis
        time.sleep(0.05)
    dash.page.wait_for_function(
        """() => {
        const d = Bokeh.documents[0], r = d.get_model_by_name('hr-x-range'), t = d.get_model_by_name('hr-src').data.t;
        if (r.end - r.start > 0.5) return false;
        const inside = Array.from(t).filter(x => x >= r.start && x <= r.end).length;
        return Math.abs(inside - 1000 * (r.end - r.start)) <= 2;
    }""",
        timeout=30_000,
    )
    x0, x1 = dash.page.evaluate(
        "() => { const r = Bokeh.documents[0].get_model_by_name('hr-x-range'); return [r.start, r.end] }"
    )
    t = np.array(dash.data("hr-src", "t"))
    assert np.array_equal(t[(t >= x0) & (t <= x1)], r.t[(r.t >= x0) & (r.t <= x1)])  # every sample


def _download(dash, which: str, folder: Path) -> Path:
    with dash.page.expect_download(timeout=60_000) as d:
        dash.click(f".hr-dl-{which} button")
    out = folder / d.value.suggested_filename
    d.value.save_as(out)
    return out


def test_exports_rerun_to_the_same_speed_series(dash, tmp_path):
    # a run that differs from the shipped scenario in a field, a schedule coefficient and any key
    dash.set_and_wait("pressure", "6.9")
    dash.set_and_wait("kp_a", "0.08 V/deg")
    dash.set_and_wait("overrides", "fluid.bulk_modulus=1.2 GPa\nload.flywheel=true", tag="textarea")
    csv = _download(dash, "csv", tmp_path)
    params = _download(dash, "params", tmp_path)
    scenario = _download(dash, "scenario", tmp_path)
    parquet = _download(dash, "parquet", tmp_path)
    mat = _download(dash, "mat", tmp_path)
    png = _download(dash, "png", tmp_path)
    assert params.name == "dashboard-params.toml" and scenario.suffix == ".toml" and csv.suffix == ".csv"
    assert 'base = "thesis-calibrated"' in params.read_text()
    assert "kp_a" in params.read_text() and "bulk_modulus" in params.read_text()
    out = tmp_path / "rerun"
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "hydrorig.cli.main",
            "simulate",
            str(scenario),
            "--params",
            str(params),
            "--out",
            str(out),
            "--format",
            "csv",
            "--no-plot",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr
    again = out / f"{scenario.stem}.csv"
    a = np.genfromtxt(csv, delimiter=",", names=True)
    b = np.genfromtxt(again, delimiter=",", names=True)
    assert np.array_equal(a["motor_speed_rad_s"], b["motor_speed_rad_s"])
    assert csv.read_text() == again.read_text()  # the whole run, column by column
    # the page's run is the full-resolution run
    assert a.size == 4001
    plotted = dash.data()
    assert max(plotted) == pytest.approx(float(a["motor_speed_rad_s"].max()), rel=1e-8)
    import pyarrow.parquet as pq
    from scipy.io import loadmat

    tab = pq.read_table(parquet)
    assert np.allclose(tab.column("motor_speed_rad_s").to_numpy(), a["motor_speed_rad_s"], rtol=1e-8, atol=1e-9)
    m = loadmat(mat)
    assert np.allclose(np.ravel(m["motor_speed_rad_s"]), a["motor_speed_rad_s"], rtol=1e-8, atol=1e-9)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000


def test_bad_input_gives_one_message_keeps_the_run_and_the_server(dash):
    n = dash.run_no()
    before = dash.data()
    dash.type("kp_a", "0.08")  # a gain without its unit
    msg = dash.error("kp_a", "swash_controller.kp_a")
    cli = subprocess.run(
        [
            sys.executable,
            "-m",
            "hydrorig.cli.main",
            "simulate",
            "standard-step",
            "--out",
            "unused",
            "--set",
            "swash_controller.kp_a=0.08",
            "--no-plot",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert cli.returncode == 2
    assert msg in " ".join(cli.stderr.split())  # the --set error text
    assert "swash_controller.kp_a" in msg and "unit" in msg
    assert dash.errors_shown() == [msg]  # one message, beside that field
    time.sleep(0.5)
    assert dash.run_no() == n and dash.data() == before  # the last good run stays
    assert dash.server.alive()  # the server still answers
    # a bad line in the any-key field: the --set syntax's own message
    dash.type("kp_a", "0.0777 V/deg")
    dash.wait_run(n)
    n = dash.run_no()
    dash.type("overrides", "fluid.bulk_modulus", tag="textarea")
    from hydrorig.cli.common import parse_sets

    with pytest.raises(Exception) as exc:
        parse_sets(["fluid.bulk_modulus"])
    assert dash.error("overrides", "expected KEY=VALUE") == exc.value.message
    dash.type("overrides", "fluid.bulk_modulu=1 GPa", tag="textarea")
    msg = dash.error("overrides", "fluid.bulk_modulu'")
    with pytest.raises(hr.ParameterError) as exc:  # what --set says about the same line
        hr.load_scenario("standard-step", {"fluid.bulk_modulu": "1 GPa"})
    assert msg == str(exc.value)
    dash.type("overrides", "", tag="textarea")
    assert dash.wait_run(n) > n
    assert dash.errors_shown() == []
    assert dash.server.alive()


def test_slider_change_to_redraw_time(dash):
    """From the key press on the backpressure slider to the redrawn plot, in the page's own clock."""
    handle = dash.page.locator(".hr-f-pressure .noUi-handle").first
    handle.focus()
    times = []
    for k in range(16):
        dash.page.evaluate("""() => {
            window.__hr = {t0: null, t1: null};
            const src = Bokeh.documents[0].get_model_by_name('hr-src');
            const n0 = src.tags[0];
            window.addEventListener('keydown', () => { window.__hr.t0 = performance.now(); }, {capture: true, once: true});
            const watch = () => {
                if (src.tags[0] > n0) { requestAnimationFrame(() => { window.__hr.t1 = performance.now(); }); }
                else { requestAnimationFrame(watch); }
            };
            requestAnimationFrame(watch);
        }""")
        handle.press("ArrowRight" if k % 2 == 0 else "ArrowLeft")
        dash.page.wait_for_function("() => window.__hr.t1 !== null", timeout=120_000)  # a kernel recompile included
        t0, t1 = dash.page.evaluate("() => [window.__hr.t0, window.__hr.t1]")
        times.append(t1 - t0)
    warm = times[1:]  # the first may meet a cold cache of the page's own
    med, mx = statistics.median(warm), max(warm)
    print(
        f"\nslider change to redraw: median {med:.0f} ms, max {mx:.0f} ms over {len(warm)} changes "
        f"(all: {', '.join(f'{t:.0f}' for t in times)})"
    )
    assert med < 2000.0  # a generous guard (the max is printed; it meets compiles on a loaded machine)
