"""The by-name call caches what it parsed, and sees a parameter set file changed on disk."""

import os

import numpy as np

import hydrorig as hr

SET = """[meta]
name = "mine"
base = "thesis-calibrated"

[fluid]
bulk_modulus = {{ value = "{beta}", source = "test" }}
"""


def test_changed_set_file_is_seen_by_the_next_call(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text(SET.format(beta="1.2 GPa"))
    a = hr.simulate("standard-step", params=str(f))
    a2 = hr.simulate("standard-step", params=str(f))
    assert np.array_equal(a.data, a2.data)
    f.write_text(SET.format(beta="0.9 GPa"))
    st = f.stat()
    os.utime(f, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000))  # a new mtime even on coarse clocks
    b = hr.simulate("standard-step", params=str(f))
    direct = hr.simulate(hr.load_scenario("standard-step", params=hr.load_params(str(f))))
    assert b.scenario.params["fluid.bulk_modulus"] == 0.9e9
    assert np.array_equal(b.data, direct.data)
    assert not np.array_equal(a.data, b.data)


def _touch(f):
    st = f.stat()
    os.utime(f, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000))


def test_changed_base_in_another_folder_is_seen(tmp_path):
    """The set derives from a base in another folder: an edit of the base is seen too."""
    (tmp_path / "bases").mkdir()
    (tmp_path / "sets").mkdir()
    base = tmp_path / "bases" / "base.toml"
    base.write_text(SET.format(beta="1.2 GPa"))
    f = tmp_path / "sets" / "derived.toml"
    f.write_text('[meta]\nname = "derived"\nbase = "../bases/base.toml"\n')
    a = hr.simulate("standard-step", params=str(f))
    assert a.scenario.params["fluid.bulk_modulus"] == 1.2e9
    base.write_text(SET.format(beta="0.9 GPa"))
    _touch(base)
    b = hr.simulate("standard-step", params=str(f))
    assert b.scenario.params["fluid.bulk_modulus"] == 0.9e9
    assert not np.array_equal(a.data, b.data)


def test_a_scenario_run_again_gives_the_same_numbers_and_a_new_one_its_own():
    """A prebuilt scenario run again reuses its preparation (same arrays bit for bit); a scenario
    changed by an override is prepared anew."""
    sc = hr.load_scenario("standard-step")
    a, a2 = hr.simulate(sc), hr.simulate(sc)
    assert np.array_equal(a.data, a2.data) and a.data is not a2.data
    b = hr.simulate(sc.set({"load.backpressure": "8 MPa"}))
    assert b.scenario.params is not None and not np.array_equal(a.data, b.data)
    off = hr.simulate(sc, energy=False)
    assert np.array_equal(a.data, off.data) and off.energy is None and a.energy["in"] > 0.0
