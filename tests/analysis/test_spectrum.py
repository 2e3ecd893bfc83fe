import numpy as np
import pytest

from hydrorig.analysis import attribute_peaks, find_peaks_psd, one_sided_view, psd_e3, psd_welch

FS, N = 1000.0, 4096


def test_sine_on_bin_peak_value_and_frequency():
    A, k = 2.0, 256  # 62.5 Hz, exactly on a bin
    t = np.arange(N) / FS
    f, P = psd_e3(3.0 + A * np.sin(2 * np.pi * k * FS / N * t))
    assert f.size == N and f[1] == FS / N and f[-1] == pytest.approx((N - 1) * FS / N)
    assert np.argmax(P[: N // 2]) == k
    assert P[k] == pytest.approx(A**2 * N / (4 * FS), rel=1e-9)  # |X| = A N / 2
    assert P[N - k] == pytest.approx(P[k])  # two-sided, mirrored
    assert P[0] == pytest.approx(0, abs=1e-20)  # mean removed
    _, Pdb = psd_e3(3.0 + A * np.sin(2 * np.pi * k * FS / N * t), db=True)
    assert Pdb[k] == pytest.approx(10 * np.log10(P[k]))
    fv, Pv = one_sided_view(f, P)
    assert fv.size == N // 2 and fv[-1] == pytest.approx(FS / 2 - FS / N)


def test_parseval_and_first_n_samples():
    rng = np.random.default_rng(3)
    x = 5 + rng.standard_normal(6000)
    f, P = psd_e3(x)
    seg = x[:N] - x[:N].mean()
    assert np.sum(P) * FS / N == pytest.approx(np.mean(seg**2), rel=1e-12)


def test_off_bin_sine_peak_within_a_bin():
    t = np.arange(N) / FS
    f, P = psd_e3(np.sin(2 * np.pi * 30.0 * t))
    assert abs(f[np.argmax(P[: N // 2])] - 30.0) <= FS / N


def test_welch_power():
    t = np.arange(8192) / FS
    f, P = psd_welch(1.5 * np.sin(2 * np.pi * 100 * t), FS, nperseg=1024)
    assert f[np.argmax(P)] == pytest.approx(100, abs=FS / 1024)
    assert np.sum(P) * (f[1] - f[0]) == pytest.approx(1.5**2 / 2, rel=0.01)


def test_ripple_peaks_found_and_attributed():
    rng = np.random.default_rng(4)
    t = np.arange(N) / FS
    fm, fp = 100 / (2 * np.pi), 183.3 / (2 * np.pi)
    freqs = [fm, fp, 2 * fm, 4 * fm, 9 * fp, 22 * fm]
    x = 100 + sum(a * np.sin(2 * np.pi * fk * t) for a, fk in zip([1, 0.8, 0.6, 0.5, 0.4, 0.3], freqs))
    x += 0.05 * rng.standard_normal(N)
    f, P = psd_e3(x)
    fpk, _ = find_peaks_psd(f, P, n=6, min_prominence_db=10)
    assert np.sort(fpk) == pytest.approx(np.sort(freqs), abs=FS / N)
    names = {a.source for a in attribute_peaks(fpk)}
    assert len(names) == 6 and "unattributed" not in names


def test_attribute_thesis_peaks():
    got = attribute_peaks([16, 30, 32, 64, 270, 352, 100], pump_speed_rad_s=183.3, motor_speed_rad_s=100.0)
    assert [a.source for a in got] == [
        "motor shaft",
        "pump shaft",
        "motor 2nd harmonic",
        "motor 4th harmonic",
        "piston passing",
        "tachometer commutator",
        "unattributed",
    ]
    assert got[4].expected == pytest.approx(9 * 183.3 / (2 * np.pi))
    assert got[5].expected == pytest.approx(22 * 100 / (2 * np.pi))
    assert np.isnan(got[6].expected)


def test_bad_input():
    with pytest.raises(ValueError, match="needs at least 4096"):
        psd_e3(np.zeros(4000))
    with pytest.raises(ValueError, match="non-finite"):
        psd_e3(np.r_[np.zeros(4095), np.nan])
    with pytest.raises(ValueError, match="must match"):
        find_peaks_psd(np.arange(10.0), np.ones(9))
