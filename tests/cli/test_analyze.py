"""`hydrorig analyze` on analytic signals, CSV and NI TDMS, against values computed here from
the formulas (independently of hydrorig's code), with and without the zero-phase low-pass;
each bad input gives one error naming the file and the column, exit 2, no traceback.

Second-order step response (unit step, 0 < zeta < 1, wd = wn sqrt(1 - zeta^2)):
    y(t) = 1 - exp(-zeta wn t) / sqrt(1 - zeta^2) * sin(wd t + arccos zeta)
    first crossing of 1 (the thesis's rise time): t_r = (pi - arccos zeta) / wd
    percent overshoot: 100 exp(-zeta pi / sqrt(1 - zeta^2)), at t = pi / wd
    undershoot (final minus the lowest value after the first peak, at t = 2 pi / wd):
        increment * exp(-2 zeta pi / sqrt(1 - zeta^2))
A sine of amplitude A has the RMS ripple A / sqrt(2) over whole periods.
"""

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from hydrorig.cli.main import app

runner = CliRunner()

FS = 1000.0
T = np.arange(0.0, 4.0, 1.0 / FS)  # 4000 samples, 0 .. 3.999 s
ZETA, WN = 0.4, 2 * np.pi * 8.0
WD = WN * math.sqrt(1 - ZETA**2)
W0, W1, T_STEP = 40.0, 100.0, 0.5  # rad/s, rad/s, s
RISE = (math.pi - math.acos(ZETA)) / WD
PCT_OS = 100.0 * math.exp(-ZETA * math.pi / math.sqrt(1 - ZETA**2))
UNDER = (W1 - W0) * math.exp(-2 * ZETA * math.pi / math.sqrt(1 - ZETA**2))
KEYS = {"steady_value", "rms_ripple", "rise_time_s", "overshoot", "percent_overshoot", "undershoot", "settling_time_s"}
RPM = 60.0 / (2 * math.pi)  # rpm per rad/s


def _y(tt):
    tt = np.maximum(tt, 0.0)
    return 1 - np.exp(-ZETA * WN * tt) / math.sqrt(1 - ZETA**2) * np.sin(WD * tt + math.acos(ZETA))


def _settling_2pct() -> float:
    """Last exit from 1 +/- 2 %, on a 1 us grid of the formula."""
    tt = np.arange(0.0, 2.0, 1e-6)
    out = np.nonzero(np.abs(_y(tt) - 1.0) > 0.02)[0]
    return float(tt[out[-1]])


def _step():
    return W0 + (W1 - W0) * _y(T - T_STEP)


def _sine(a=3.0, f=5.0, mean=100.0):
    return mean + a * np.sin(2 * np.pi * f * T)


def _noise():
    """High-frequency noise: tones at 380 and 440 Hz (above the thesis's 250 Hz cut-off)."""
    return 2.0 * np.sin(2 * np.pi * 380.0 * T + 0.3) + 2.0 * np.sin(2 * np.pi * 440.0 * T + 1.1)


def _write_csv(path, x, header="speed", time=T):
    with open(path, "w") as fh:
        fh.write(f"time,{header}\n")
        for ti, xi in zip(time, x):
            fh.write(f"{ti:.6f},{float(xi)!r}\n")
    return path


def _write_tdms(path, x, unit="rad/s", extra=None):
    from nptdms import ChannelObject, GroupObject, TdmsWriter

    props = {"wf_increment": 1.0 / FS, "wf_start_offset": 0.0, "unit_string": unit}
    chans = [
        ChannelObject("Rig", "Speed", np.asarray(x, float), properties=props),
        ChannelObject("Rig", "Pressure", np.full(x.size, 5.0), properties={**props, "unit_string": "MPa"}),
        ChannelObject("Other", "Pressure", np.full(x.size, 1.0), properties={**props, "unit_string": "MPa"}),
    ]
    with TdmsWriter(str(path)) as w:
        w.write_segment([GroupObject("Rig"), GroupObject("Other"), *chans, *(extra or [])])
    return path


def _json(args):
    res = runner.invoke(app, ["analyze", *map(str, args), "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)  # exactly one JSON object on stdout
    assert set(out) == KEYS
    return out


def _check_step(m, rise_tol=2e-4):
    assert m["steady_value"] == pytest.approx(W1, rel=1e-6)
    assert m["rise_time_s"] == pytest.approx(RISE, abs=rise_tol)
    assert m["percent_overshoot"] == pytest.approx(PCT_OS, rel=5e-3)
    assert m["overshoot"] == pytest.approx(PCT_OS / 100 * (W1 - W0), rel=5e-3)
    assert m["undershoot"] == pytest.approx(UNDER, rel=1e-2)
    assert m["settling_time_s"] == pytest.approx(_settling_2pct(), abs=1.5e-3)


# ------------------------------------------------------------------ step response
@pytest.mark.parametrize("fmt", ["csv", "tdms"])
def test_second_order_step(tmp_path, fmt):
    x = _step()
    if fmt == "csv":
        f, sig = _write_csv(tmp_path / "step.csv", x), "speed"
    else:
        f, sig = _write_tdms(tmp_path / "step.tdms", x), "Rig/Speed"  # waveform timing, no time channel
    m = _json([f, "--signal", sig, "--step-at", T_STEP])
    _check_step(m)
    assert m["rms_ripple"] == pytest.approx(0.0, abs=1e-6)


def test_second_order_step_detected_step_time(tmp_path):
    """Without --step-at the step is found where the signal leaves its initial level (a few
    samples after the true step for a response that starts with zero slope)."""
    m = _json([_write_csv(tmp_path / "step.csv", _step()), "--signal", "speed"])
    assert RISE - 5e-3 < m["rise_time_s"] <= RISE + 1e-4
    assert m["percent_overshoot"] == pytest.approx(PCT_OS, rel=5e-3)


def test_step_from_the_start_of_the_log(tmp_path):
    """A response that starts moving at the first sample: the step is the start of the log."""
    x = W0 + (W1 - W0) * _y(T)
    m = _json([_write_csv(tmp_path / "start.csv", x), "--signal", "speed"])
    assert m["rise_time_s"] == pytest.approx(RISE, abs=2e-4)
    assert m["percent_overshoot"] == pytest.approx(PCT_OS, rel=5e-3)


@pytest.mark.parametrize("how", ["--units", "header", "tdms"])
def test_units_are_converted_to_si(tmp_path, how):
    x_rpm = _step() * RPM
    if how == "--units":
        args = [_write_csv(tmp_path / "rpm.csv", x_rpm), "--signal", "speed", "--units", "rpm"]
    elif how == "header":
        args = [_write_csv(tmp_path / "rpm.csv", x_rpm, header="speed [rpm]"), "--signal", "speed"]
    else:
        args = [_write_tdms(tmp_path / "rpm.tdms", x_rpm, unit="rpm"), "--signal", "Speed"]  # unique channel name
    m = _json([*args, "--step-at", T_STEP])
    _check_step(m)  # rad/s: the SI values


@pytest.mark.parametrize("fmt", ["csv", "tdms"])
def test_lowpass_removes_high_frequency_noise(tmp_path, fmt):
    x = _step() + _noise()
    f = _write_csv(tmp_path / "noisy.csv", x) if fmt == "csv" else _write_tdms(tmp_path / "noisy.tdms", x)
    sig = "speed" if fmt == "csv" else "Rig/Speed"
    raw = _json([f, "--signal", sig, "--step-at", T_STEP])
    assert raw["rms_ripple"] > 1.5  # the tones: 2 sqrt(2 / 2) = 2 rad/s RMS
    assert abs(raw["percent_overshoot"] - PCT_OS) > 1.0
    clean = _json([f, "--signal", sig, "--step-at", T_STEP, "--lowpass", 250])
    assert clean["rms_ripple"] < 0.1
    assert clean["steady_value"] == pytest.approx(W1, abs=0.02)
    assert clean["rise_time_s"] == pytest.approx(RISE, abs=3e-4)
    assert clean["percent_overshoot"] == pytest.approx(PCT_OS, rel=1e-2)
    assert clean["undershoot"] == pytest.approx(UNDER, rel=2e-2)
    assert clean["settling_time_s"] == pytest.approx(_settling_2pct(), abs=2e-3)


# ------------------------------------------------------------------ ripple
@pytest.mark.parametrize("fmt", ["csv", "tdms"])
def test_sine_rms_ripple(tmp_path, fmt):
    a = 3.0
    x = _sine(a)
    f = _write_csv(tmp_path / "sine.csv", x) if fmt == "csv" else _write_tdms(tmp_path / "sine.tdms", x)
    m = _json([f, "--signal", "speed" if fmt == "csv" else "Speed"])
    assert m["rms_ripple"] == pytest.approx(a / math.sqrt(2), rel=1e-6)
    assert m["steady_value"] == pytest.approx(100.0, rel=1e-9)
    for k in ("rise_time_s", "overshoot", "percent_overshoot", "undershoot", "settling_time_s"):
        assert m[k] is None  # no step in a steady record


def test_sine_with_noise_and_lowpass(tmp_path):
    a = 3.0
    f = _write_csv(tmp_path / "sine.csv", _sine(a) + _noise())
    raw = _json([f, "--signal", "speed"])
    assert raw["rms_ripple"] == pytest.approx(math.sqrt(a**2 / 2 + 2**2 / 2 + 2**2 / 2), rel=1e-2)
    clean = _json([f, "--signal", "speed", "--lowpass", 250])
    assert clean["rms_ripple"] == pytest.approx(a / math.sqrt(2), rel=1e-2)


def test_sine_in_mpa_gives_pascal(tmp_path):
    f = _write_csv(tmp_path / "p.csv", _sine(0.5, mean=6.9), header="P1")
    m = _json([f, "--signal", "P1", "--units", "MPa"])
    assert m["steady_value"] == pytest.approx(6.9e6, rel=1e-9)
    assert m["rms_ripple"] == pytest.approx(0.5e6 / math.sqrt(2), rel=1e-6)


# ------------------------------------------------------------------ table and figures
def test_table_and_figures(tmp_path, monkeypatch):
    import re

    from matplotlib.figure import Figure

    titles = []
    save = Figure.savefig

    def spy(fig, *a, **kw):
        titles.append(" ".join(ax.get_title() for ax in fig.axes))
        return save(fig, *a, **kw)

    monkeypatch.setattr(Figure, "savefig", spy)
    f = _write_csv(tmp_path / "step.csv", _step())
    out = tmp_path / "fig"
    res = runner.invoke(app, ["analyze", str(f), "--signal", "speed", "--step-at", "0.5", "--out", str(out)])
    assert res.exit_code == 0, res.output
    text = " ".join(res.output.split())
    assert "Eq 2.1" in text and "Eq 2.2" in text and "Section 2.5" in text
    pct = float(re.search(r"percent overshoot\s*\S\s*([0-9.]+)", text).group(1))
    assert pct == pytest.approx(PCT_OS, rel=5e-3)
    assert sorted(p.name for p in out.iterdir()) == ["step_speed_psd.png", "step_speed_step.png"]
    for p in out.iterdir():
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(titles) == 2 and all("step.csv" in t and "speed" in t for t in titles)
    assert any("PSD" in t and "Eq E.3" in t for t in titles)


def test_json_with_figures_keeps_stdout_clean(tmp_path):
    f = _write_tdms(tmp_path / "log.tdms", _step())
    res = runner.invoke(
        app, ["analyze", str(f), "--signal", "Rig/Speed", "--step-at", "0.5", "--json", "--out", str(tmp_path / "o")]
    )
    assert res.exit_code == 0, res.output
    _check_step(json.loads(res.stdout))  # "wrote ..." went to stderr
    assert (tmp_path / "o" / "log_Rig_Speed_step.png").exists() and (tmp_path / "o" / "log_Rig_Speed_psd.png").exists()
    assert not list((tmp_path / "o").glob(".*tmp"))


# ------------------------------------------------------------------ bad input
def _bad(args, file, column):
    res = runner.invoke(app, ["analyze", *map(str, args)])
    assert res.exit_code == 2, res.output
    text = res.output
    assert "Traceback" not in text
    assert res.exception is None or isinstance(res.exception, SystemExit)
    assert str(file) in text and f"'{column}'" in text, text
    assert sum(1 for line in text.splitlines() if "error" in line) == 1
    return text


def test_missing_column(tmp_path):
    f = _write_csv(tmp_path / "log.csv", _step())
    text = _bad([f, "--signal", "sped"], f, "sped")
    assert "missing" in text and "did you mean 'speed'" in text


def test_missing_time_column(tmp_path):
    f = tmp_path / "notime.csv"
    f.write_text("a,speed\n" + "".join(f"{i},{v}\n" for i, v in enumerate(_step())))
    text = _bad([f, "--signal", "speed"], f, "t")
    assert "--time" in text
    _bad([f, "--signal", "speed", "--time", "clock"], f, "clock")


def test_non_monotonic_time(tmp_path):
    tt = T.copy()
    tt[1200], tt[1201] = tt[1201], tt[1200]
    f = _write_csv(tmp_path / "back.csv", _step(), time=tt)
    text = _bad([f, "--signal", "speed"], f, "time")
    assert "does not increase" in text


def test_nan_in_signal(tmp_path):
    x = _step()
    x[700] = np.nan
    f = _write_csv(tmp_path / "nan.csv", x)
    text = _bad([f, "--signal", "speed"], f, "speed")
    assert "NaN" in text


def test_tdms_bad_inputs(tmp_path):
    from nptdms import ChannelObject

    f = _write_tdms(tmp_path / "log.tdms", _step())
    _bad([f, "--signal", "Rig/Sped"], f, "Rig/Sped")  # missing channel
    _bad([f, "--signal", "Pressure"], f, "Pressure")  # in two groups: not unique
    x = _step()
    x[10] = np.nan
    f2 = _write_tdms(tmp_path / "nan.tdms", x)
    assert "NaN" in _bad([f2, "--signal", "Rig/Speed"], f2, "Rig/Speed")
    tt = T.copy()
    tt[50] = tt[40]
    f3 = _write_tdms(
        tmp_path / "time.tdms", _step(), extra=[ChannelObject("Rig", "Time", tt, properties={"unit_string": "s"})]
    )
    assert "does not increase" in _bad([f3, "--signal", "Rig/Speed", "--time", "Rig/Time"], f3, "Rig/Time")


def test_bad_unit_and_lowpass(tmp_path):
    f = _write_csv(tmp_path / "log.csv", _step())
    assert "furlongs" in _bad([f, "--signal", "speed", "--units", "furlongs/fortnightx"], f, "speed")
    assert "--lowpass" in _bad([f, "--signal", "speed", "--lowpass", 600], f, "speed")  # above fs/2
    assert "step time" in _bad([f, "--signal", "speed", "--step-at", 9], f, "speed")


def test_missing_file(tmp_path):
    f = tmp_path / "nope.csv"
    res = runner.invoke(app, ["analyze", str(f), "--signal", "speed"])
    assert res.exit_code == 2 and "Traceback" not in res.output and str(f) in res.output
