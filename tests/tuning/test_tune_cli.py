"""``hydrorig tune ...``: tables printed, CSVs with the documented column names (docs/tuning.md)."""

import csv

import pytest
from typer.testing import CliRunner

from hydrorig.cli.main import app

runner = CliRunner()


def read(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_critical_gain_csv(tmp_path):
    """The CSV's critical gains checked independently of the bisections that found them: the
    linearised loop, discretised here (scipy ZOH), has its largest closed-loop pole on the unit
    circle at the listed K_cr (inside at 0.97 K_cr, outside at 1.03 K_cr) at the listed
    frequency; the engine's loop settles at 0.9 x the simulated K_cr and oscillates at 1.1 x,
    near the listed frequency (amplitude and zero crossings counted here)."""
    import numpy as np
    from scipy.signal import cont2discrete

    import hydrorig as hr
    from hydrorig.tuning.linear import linearize_pump
    from hydrorig.tuning.simulation import run_pump_p
    from hydrorig.units import DEG

    out = tmp_path / "cg.csv"
    res = runner.invoke(app, ["tune", "critical-gain", "--pressures", "0,6.9", "--method", "both", "-o", str(out)])
    assert res.exit_code == 0, res.output
    rows = read(out)
    assert list(rows[0])[:6] == ["pressure_MPa", "method", "kcr", "freq_Hz", "kcr_thesis", "freq_Hz_thesis"]
    assert [r["method"] for r in rows] == ["linearize", "simulate", "linearize", "simulate"]
    pset = hr.load_params("thesis")
    for r in rows:
        p, kcr, f = float(r["pressure_MPa"]) * 1e6, float(r["kcr"]), float(r["freq_Hz"])
        if r["method"] == "linearize":
            pl = linearize_pump(pset, p)
            ad, bd, cd, _, _ = cont2discrete((pl.A, pl.B, pl.C, pl.D), pl.dt, method="zoh")
            rho = {}
            for k in (0.97, 1.0, 1.03):
                ev = np.linalg.eigvals(ad - pl.sign * (k * kcr / DEG) * bd @ cd)
                rho[k] = ev[np.argmax(abs(ev))]
            assert abs(rho[0.97]) < 1.0 < abs(rho[1.03])
            assert abs(rho[1.0]) == pytest.approx(1.0, abs=2e-5)
            assert abs(np.angle(rho[1.0])) / (2 * np.pi * pl.dt) == pytest.approx(f, rel=2e-3)
        else:
            amp, freq = {}, {}
            for k in (0.9, 1.1):
                run, _ = run_pump_p(pset, p, k * kcr / DEG)
                late = run.t >= 2.0
                x = run["swash_deg"][late] - run["swash_deg"][late].mean()
                amp[k] = np.ptp(x)
                up = np.nonzero((x[:-1] < 0) & (x[1:] >= 0))[0]
                freq[k] = (up.size - 1) / (run.t[late][up[-1]] - run.t[late][up[0]]) if up.size > 1 else float("nan")
            assert amp[0.9] < 0.01 and amp[1.1] > 1.0  # deg: settled, and a sustained oscillation
            assert freq[1.1] == pytest.approx(f, rel=0.1)
    # the measured critical gain of Table 3.1 at 0 MPa, to which the amplifier gain was calibrated
    assert float(rows[0]["kcr"]) == pytest.approx(0.14, rel=0.04)


def test_critical_gain_bad_pressures(tmp_path):
    res = runner.invoke(app, ["tune", "critical-gain", "--pressures", "0:30:1", "-o", str(tmp_path / "x.csv")])
    assert res.exit_code == 2
    assert not (tmp_path / "x.csv").exists()


def test_zn_default_reproduces_tables(tmp_path):
    """Every design recomputed here from the thesis's K_cr and period (Table 3.3: P_cr = 2 pi x
    the listed value, the erratum; Table 4.1: K_cr 0.021, P_cr 0.035 s) with the rules written
    out below, and within 5 % of the designs the thesis prints (rounded to two figures)."""
    import math

    from hydrorig.params import thesis_table

    out = tmp_path / "zn.csv"
    res = runner.invoke(app, ["tune", "zn", "-o", str(out)])
    assert res.exit_code == 0, res.output
    rows = {r["controller"]: r for r in read(out)}
    assert list(read(out)[0])[:4] == ["pressure_MPa", "kp", "ki", "kd"]
    rules = {"P": (0.5, 0.0, 0.0), "PI": (0.45, 0.54, 0.0), "PID": (0.6, 1.2, 0.075)}

    def check(row, kcr, pcr, rule, printed):
        a, b, c = rules[rule]
        want = (a * kcr, b * kcr / pcr, c * kcr * pcr)
        got = tuple(float(row[k]) for k in ("kp", "ki", "kd"))
        assert got == pytest.approx(want, rel=1e-4), row["controller"]
        for g, w in zip(want, printed):
            if not math.isnan(w):
                assert g == pytest.approx(w, rel=0.05), (row["controller"], g, w)

    t = thesis_table("3.3")
    for i, name in enumerate(t["controller"]):
        pcr = 2 * math.pi * float(t["period_listed_s"][i])
        check(
            rows[name],
            float(t["critical_gain_V_per_deg"][i]),
            pcr,
            "PID",
            (float(t["kp_V_per_deg"][i]), float(t["ki_V_per_deg_s"][i]), float(t["kd_V_s_per_deg"][i])),
        )
    b41 = thesis_table("4.1")
    for i, name in enumerate(b41["controller"]):
        check(
            rows[f"bypass {name}"],
            0.021,
            0.035,
            name,
            (float(b41["kp_V_per_rad_s"][i]), float(b41["ki_V_per_rad"][i]), float(b41["kd_V_s2_per_rad"][i])),
        )
    assert len(rows) == len(t["controller"]) + len(b41["controller"])


def test_schedule_writes_designs_and_toml(tmp_path, pset):
    """The written coefficients are the least-squares fits of Eqs 3.2-3.4 to Table 3.3, checked
    by their normal equations here: the residuals of ln K_p and ln K_i are orthogonal to
    (1, P), those of K_d to (1, P, P^2)."""
    import re
    import tomllib

    import numpy as np

    from hydrorig.params import thesis_table

    out, toml = tmp_path / "s.csv", tmp_path / "s.toml"
    res = runner.invoke(app, ["tune", "schedule", "-o", str(out), "--toml", str(toml)])
    assert res.exit_code == 0, res.output
    assert list(read(out)[0])[:4] == ["pressure_MPa", "kp", "ki", "kd"]
    table = tomllib.loads(toml.read_text())["swash_controller"]
    c = {k: float(v["value"].split()[0]) for k, v in table.items() if k != "kind"}
    assert table["kind"]["value"] == "scheduled"
    for k, v in c.items():  # the printed hand-off is the same schedule
        m = re.search(rf"swash_controller\.{k}=(\S+)", res.output)
        assert m and float(m.group(1)) == pytest.approx(v, rel=1e-9), k
    t = thesis_table("3.3")
    p = np.asarray(t["pressure_MPa"], float)
    basis1, basis2 = np.vstack([np.ones_like(p), p]), np.vstack([np.ones_like(p), p, p * p])
    for gain, a, b in (("kp_V_per_deg", "kp_a", "kp_b"), ("ki_V_per_deg_s", "ki_a", "ki_b")):
        r = np.log(np.asarray(t[gain], float)) - (np.log(c[a]) + c[b] * p)
        assert np.abs(basis1 @ r).max() < 1e-4 * len(p), (gain, basis1 @ r)
    kd = np.asarray(t["kd_V_s_per_deg"], float)
    r = kd - (c["kd_c2"] * p * p + c["kd_c1"] * p + c["kd_c0"])
    assert np.abs(basis2 @ r).max() < 1e-4 * np.abs(basis2 @ kd).max(), basis2 @ r
    # and a fit, not a copy of the printed Eq 3.2 (0.0777 exp(0.142 P))
    assert c["kp_a"] != pytest.approx(0.0777, rel=1e-3)


def _radius(plant, gain):
    """Largest closed-loop pole magnitude of the linearised loop under the P gain ``gain``,
    discretised here with scipy's zero-order hold."""
    import numpy as np
    from scipy.signal import cont2discrete

    ad, bd, cd, _, _ = cont2discrete((plant.A, plant.B, plant.C, plant.D), plant.dt, method="zoh")
    return float(np.abs(np.linalg.eigvals(ad - plant.sign * gain * bd @ cd)).max())


def test_te_and_bypass(tmp_path):
    """T_e identified at each pressure puts the linearised loop on its stability boundary at
    the measured K_cr of Table 3.1 (the definition of the identification), and the bypass
    loop's K_cr is its boundary too (both checked with a discretisation made here)."""
    import hydrorig as hr
    from hydrorig.params import thesis_table
    from hydrorig.tuning.linear import linearize_bypass, linearize_pump
    from hydrorig.tuning.te import plant_with_te
    from hydrorig.units import DEG

    pset = hr.load_params("thesis")
    res = runner.invoke(app, ["tune", "te", "-o", str(tmp_path / "te.csv")])
    assert res.exit_code == 0, res.output
    rows = read(tmp_path / "te.csv")
    t31 = thesis_table("3.1")
    assert [float(r["pressure_MPa"]) for r in rows] == pytest.approx([float(v) for v in t31["pressure_MPa"]])
    for r, kcr in zip(rows, t31["critical_gain_V_per_deg"]):
        te = float(r["te_gain_s"])
        assert 0 < te < 0.1
        pl = plant_with_te(linearize_pump(pset, float(r["pressure_MPa"]) * 1e6), te)
        assert _radius(pl, float(kcr) / DEG) == pytest.approx(1.0, abs=1e-3), r["pressure_MPa"]
    res = runner.invoke(
        app,
        [
            "tune",
            "bypass",
            "--method",
            "linearize",
            "-o",
            str(tmp_path / "b.csv"),
            "--designs-out",
            str(tmp_path / "bd.csv"),
        ],
    )
    assert res.exit_code == 0, res.output
    b = read(tmp_path / "b.csv")
    kcr = float(b[0]["kcr"])
    assert 0.005 < kcr < 0.015
    pl = linearize_bypass(pset, 4e6, 100.0)
    assert _radius(pl, 0.97 * kcr) < 1.0 < _radius(pl, 1.03 * kcr)
    designs = read(tmp_path / "bd.csv")
    assert [r["controller"] for r in designs] == ["P", "PI", "PID"]
    pcr = float(designs[0]["pcr_s"])
    assert [float(r["kp"]) for r in designs] == pytest.approx([0.5 * kcr, 0.45 * kcr, 0.6 * kcr], rel=1e-4)
    assert float(designs[2]["ki"]) == pytest.approx(1.2 * kcr / pcr, rel=1e-4)


def test_linearize_pump_uses_its_te_argument():
    import numpy as np

    import hydrorig as hr
    from hydrorig.tuning.linear import linearize_pump
    from hydrorig.tuning.te import plant_with_te

    pset = hr.load_params("thesis")
    base = linearize_pump(pset, 6.9e6)
    given = linearize_pump(pset, 6.9e6, te=0.5 * base.op.te)
    assert np.allclose(given.A, plant_with_te(base, 0.5 * base.op.te).A, rtol=1e-6)
