"""Results are written under a temporary name and renamed: a failed write never damages a file."""

import numpy as np
import pyarrow.parquet as pq
import pytest

import hydrorig as hr
from hydrorig.engine.columns import RESULT_COLUMNS
from hydrorig.io import atomic_path


def test_csv_and_parquet_columns(tmp_path):
    r = hr.simulate("pump-step")
    r.write_csv(tmp_path / "a.csv")
    r.write_parquet(tmp_path / "a.parquet")
    header = (tmp_path / "a.csv").read_text().splitlines()[0].split(",")
    assert tuple(header) == RESULT_COLUMNS
    t = pq.read_table(tmp_path / "a.parquet")
    assert tuple(t.column_names) == RESULT_COLUMNS
    assert np.allclose(t["swash_deg"].to_numpy(), r["swash_deg"])
    assert not list(tmp_path.glob(".*tmp"))


def test_failed_write_leaves_the_old_file(tmp_path):
    target = tmp_path / "keep.csv"
    target.write_text("old\n")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("boom")
    assert target.read_text() == "old\n"
    assert not list(tmp_path.glob(".*tmp"))


def test_unphysical_run_stops_with_time_and_state():
    """A non-finite state stops the run with the simulated time and the state."""
    from hydrorig.circuit.steady_state import SteadyState

    with pytest.raises(hr.SimulationError) as e:
        hr.simulate("pump-step", initial=SteadyState(0.1, float("nan"), 0.0, 0.0, 0.0))
    assert "t = 0.0010 s" in str(e.value) and "line.pressure=nan" in str(e.value)


def test_too_stiff_plant_is_refused():
    with pytest.raises(hr.SimulationError) as e:
        # physical values (a bulk modulus of 1e15 Pa is refused by its range): tiny volumes
        hr.simulate("standard-step", overrides={"pump.volume": "1e-12 m^3", "hydraulic_motor.volume": "1e-12 m^3"})
    assert "too stiff" in str(e.value)
