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
