"""Circuits as data: validation errors, the gas-charged accumulator, and the C print of the
generated right-hand side against the compiled kernel."""

import shutil
import textwrap

import numpy as np
import pytest

import hydrorig as hr
from hydrorig.circuit import CircuitError, load_circuit, shipped_circuits
from hydrorig.engine.simulate import build_for

GOOD = """
[circuit]
name = "mini"
connections = [
  "line.p -> pump.p, rv1.p, drive.p, plate.p",
  "drive.torque -> plate.torque",
  "plate.omega -> drive.omega",
  "plate.theta -> pump.theta",
  "pump.q -> line.q_in",
  "pump.q_leak, rv1.q -> line.q_out",
]
[components]
drive = "dc_motor"
plate = "swashplate"
pump = "pump"
line = { type = "node", params = { volume = "pump.volume" } }
rv1 = { type = "relief_valve", params = { setting = "relief.rv1_setting" } }
[actuators]
dc = "drive.u"
"""


def _write(tmp_path, text):
    p = tmp_path / "mini.toml"
    p.write_text(textwrap.dedent(text))
    return p


def test_every_shipped_circuit_loads():
    assert {"full", "pump-relief", "valve-bench", "motor-needle", "full-accumulator"} <= set(shipped_circuits())
    for n in shipped_circuits():
        assert load_circuit(n).name == n


def test_a_good_small_circuit_loads(tmp_path):
    d = load_circuit(_write(tmp_path, GOOD))
    assert [i.name for i in d.instances] == ["drive", "plate", "pump", "line", "rv1"]


@pytest.mark.parametrize(
    "change, words",
    [
        (('pump = "pump"', 'pump = "pumpp"'), ("components.pump", "unknown component type 'pumpp'")),
        (("pump.q -> line.q_in", "pump.flow -> line.q_in"), ("pump.flow -> line.q_in", "has no port 'flow'")),
        (("plate.theta -> pump.theta", "plate.omega -> drive.omega"), ("drive.omega", "already driven")),
        (('"plate.theta -> pump.theta",', ""), ("pump.theta", "is not connected")),
        (("line.p -> pump.p", "pump.q -> pump.p"), ("pump.q -> pump.p", "different kinds")),
        (
            ('"pump.q -> line.q_in",', '"pump.q -> line.q_in", "rv1.q -> drive.u",'),
            ("rv1.q -> drive.u", "different kinds"),
        ),
        (("pump.q -> line.q_in", "line.q_in -> pump.q"), ("line.q_in -> pump.q", "is an input, not an output")),
    ],
)
def test_bad_circuits_name_the_file_and_the_connection(tmp_path, change, words):
    path = _write(tmp_path, GOOD.replace(*change))
    with pytest.raises(CircuitError) as e:
        load_circuit(path)
    msg = str(e.value)
    assert str(path) in msg
    for w in words:
        assert w in msg


def test_unknown_circuit_lists_the_shipped_ones():
    with pytest.raises(CircuitError) as e:
        load_circuit("no-such-circuit")
    assert "full-accumulator" in str(e.value)


# ---------------------------------------------------------------- the accumulator
def _acc_run(**over):
    o = {"scenario.circuit": "full-accumulator"}
    o.update(over)
    return hr.simulate("standard-step", params="thesis-calibrated", overrides=o)


def test_accumulator_gives_back_the_gas_law():
    """A charge (40 -> 100 rad/s raises the pressure) and a discharge (back to 40) through the
    port's restriction: wherever the flow has died out, the node pressure and the stored oil
    volume satisfy P (V_0 - V_f)^n = p_0 V_0^n (within 0.5 %), and the cycle closes."""
    p = hr.load_params("thesis-calibrated")
    p0, v0, n = p["accumulator.precharge_pressure"], p["accumulator.volume"], p["accumulator.polytropic_index"]
    r = _acc_run(
        **{
            "command.times": ["0 s", "1 s", "2.5 s"],
            "command.values": ["40 rad/s", "100 rad/s", "40 rad/s"],
            "scenario.duration": "4 s",
        }
    )
    P, vf, q = r["pump_pressure_Pa"], r["accumulator_volume_m3"], r["accumulator_flow_m3_s"]
    t = r.t
    for t_check in (0.0, 0.95, 2.45, 3.95):
        k = int(np.argmin(abs(t - t_check)))
        assert P[k] > p0 and vf[k] > 0.0  # charged: above the precharge
        assert abs(q[k]) < 1e-3 * np.max(abs(q))  # settled
        assert P[k] * (v0 - vf[k]) ** n == pytest.approx(p0 * v0**n, rel=0.005)
    k1, k2 = int(np.argmin(abs(t - 0.95))), int(np.argmin(abs(t - 3.95)))
    assert vf[k2] == pytest.approx(vf[k1], rel=0.01)  # the cycle closes
    assert vf.max() > 1.1 * vf[k1]  # and it did store oil


def test_flow_balance_closes_with_the_accumulator():
    r = _acc_run()
    v = r.volumes
    c = r.circuit
    cap = c.value("line.cap")
    dp = r["pump_pressure_Pa"][-1] - r["pump_pressure_Pa"][0]
    iw = c.state_index("wall.v")
    x0 = r.initial.vector(c)
    # the wall's stored volume at the end, from its equilibrium with the settled pressure
    dvw = c.value("wall.c_w") * r["pump_pressure_Pa"][-1] - x0[iw]
    out = v["motor"] + v["bypass"] + v["leak"] + v["relief"] + v["accumulator"] - v["cavitation"] + cap * dp + dvw
    assert abs(v["accumulator"]) > 0.0
    assert out == pytest.approx(v["pump"], rel=2e-3)
    dvf = r["accumulator_volume_m3"][-1] - r["accumulator_volume_m3"][0]
    assert v["accumulator"] - v["acc.v_clip"] == pytest.approx(dvf, rel=1e-6, abs=1e-12)


# ---------------------------------------------------------------- the C print
@pytest.mark.skipif(not (shutil.which("cc") or shutil.which("gcc")), reason="no C compiler")
@pytest.mark.parametrize("circuit", ["full", "full-accumulator", "pump-relief"])
def test_printed_c_rhs_equals_the_kernel(circuit):
    from hydrorig.circuit.cprint import bind, c_source, compile_shared, translate

    name = "pump-step" if circuit == "pump-relief" else "standard-step"
    sc = hr.load_scenario(name, params="thesis-calibrated", overrides={"scenario.circuit": circuit})
    c = build_for(sc)
    arrays = ("p",) + tuple(t.replace(".", "_", 1) for t in c.kernel.TABLES)
    lib = compile_shared(c_source(c.kernel.rhs, name="rhs", arrays=arrays))
    f = bind(lib, translate(c.kernel.rhs, name="rhs", arrays=arrays)[-1])
    rng = np.random.default_rng(1)
    x0 = c.initial_states(c.zero_state())
    base = np.array(
        [
            {"A": 3.0, "rad": 0.15, "rad/s": 30.0, "Pa": 6e6, "m^3/s": 1e-4, "m^3/s^2": 1e-2, "m^3": 1e-5}.get(u, 1.0)
            for u in c.state_units
        ]
    )
    for _ in range(50):
        x = x0 + base * rng.uniform(-1.0, 2.0, x0.size)
        h = list(c.held_values(x).values())
        args = (c.p, *c.table_arrays(), *x, rng.uniform(-5, 5), rng.uniform(-2, 2), 0.0, 1.0, 0.0, *h)
        a, b = np.array(c.kernel.rhs(*args)), np.array(f(*args))
        assert np.all(np.abs(a - b) <= 1e-12 * np.maximum(np.abs(a), 1e-300))


@pytest.mark.parametrize(
    "change, words",
    [
        (('"pump.q -> line.q_in",', '"pump.q -> line.q_in", "pump.q -> line.q_in",'), ("summed into line.q_in twice",)),
        (("rv1 = {", "rv_1 = {"), ("components.rv_1", "not a usable instance name")),
        (("rv1 = {", "in = {"), ("components.in", "not a usable instance name")),
    ],
)
def test_more_bad_circuits(tmp_path, change, words):
    text = GOOD.replace(*change)
    if "rv_1" in text or "in = {" in text:
        text = text.replace("rv1.", "rv_1." if "rv_1" in text else "in.")
    path = _write(tmp_path, text)
    with pytest.raises(CircuitError) as e:
        load_circuit(path)
    for w in words:
        assert w in str(e.value)


def test_a_sensor_must_be_an_output_of_its_kind(tmp_path):
    path = _write(tmp_path, GOOD + '\n[sensors]\nangle = "line.p"\n')
    with pytest.raises(CircuitError) as e:
        load_circuit(path)
    assert "sensors.angle" in str(e.value) and "kind 'angle'" in str(e.value)
