"""Assemble the numeric plant for one scenario: parameter array, Te table, configuration flags.

Configurations (SPEC, Conventions), chosen by ``scenario.circuit``:
- ``full``: pump -> one node -> motor with RV2 (backpressure), bypass valve, RV1 (Figures 2.5, 5.1).
- ``pump-relief``: pump against a test relief valve at ``bench.relief_setting``, no motor
  (Chapter 3, Appendix B.4).  Node volume V_p + V_m (pump chamber and the rig's lines).
- ``valve-bench``: pump at full stroke (swashplate held on its maximum stop), test relief valve
  setting the valve's supply pressure, servo valve to tank in a flow loop (Figure 4.2).
- ``motor-needle``: a relief-held supply at ``bench.supply_pressure`` feeding the motor through a
  needle valve whose opening is the command, motor outlet to tank (Section D.2).  The supply
  side is a source Q = min(opening C_n sqrt(P_s - P), Q_pump,max) into the motor node.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..components import relief_valve
from ..components.pump import flow_coefficient
from ..control.build import bypass_controller_params, flow_controller_params, swash_controller_params
from ..params import ParameterSet, thesis_table
from . import layout as L


@dataclass(frozen=True)
class Circuit:
    """Numeric arrays the compiled engine runs on."""

    p: np.ndarray
    te_grid: np.ndarray
    cp_sw: np.ndarray
    cp_by: np.ndarray
    circuit: str

    def value(self, name: str) -> float:
        return float(self.p[L.PARAM_NAMES.index(name)])


TE_GRID_STEP = 0.05e6  # Pa
TE_GRID_MAX = 13.8e6   # Pa; held constant above (Table 3.2's range)


def te_curve(pset: ParameterSet) -> np.ndarray:
    """T_e(P) [s] on a uniform 0.05 MPa grid over 0-13.8 MPa, by the set's model, times te_scale.

    ``table``: Table 3.2 interpolated log-linearly (SPEC errata: the default); ``eq3.1``: the
    printed polynomial, floored at 0.1 ms.  The engine interpolates this grid linearly
    (no exp or search in the hot loop; the difference from exact log-linear is < 0.1 %).
    """
    from ..components.dc_motor import te_eq31

    grid = np.arange(0.0, TE_GRID_MAX + 0.5 * TE_GRID_STEP, TE_GRID_STEP)
    if pset["amplifier.te_model"] == "table":
        t = thesis_table("3.2")
        te = np.exp(np.interp(grid, np.asarray(t["pressure_MPa"]) * 1e6, np.log(np.asarray(t["te_s"]))))
    else:
        te = np.array([te_eq31(x) for x in grid])
    return te * pset["amplifier.te_scale"]


def build_circuit(pset: ParameterSet, scenario) -> Circuit:
    """Plant and controller arrays for ``scenario`` with parameter set ``pset``."""
    g = pset.get
    p = np.zeros(L.N_PARAM)
    kqp = flow_coefficient(g("pump.speed"), g("pump.n_pistons"), g("pump.piston_area"), g("pump.pitch_radius"))
    circuit = scenario.circuit
    has_motor = circuit in ("full", "motor-needle")
    p[L.P_KQP] = kqp
    p[L.P_CTP] = g("pump.leakage") if circuit != "motor-needle" else 0.0
    p[L.P_CM] = g("hydraulic_motor.leakage")
    p[L.P_VOL] = g("pump.volume") + g("hydraulic_motor.volume") if circuit != "motor-needle" else g("hydraulic_motor.volume")
    p[L.P_BETA] = g("fluid.bulk_modulus")
    p[L.P_JSW] = g("swashplate.inertia") + g("dc_motor.inertia")
    p[L.P_BSW] = g("swashplate.viscous") + g("dc_motor.viscous")
    p[L.P_TFC] = g("swashplate.coulomb")
    p[L.P_S1] = g("swashplate.s1")
    p[L.P_S2] = g("swashplate.s2")
    scale = g("swashplate.pressure_torque_scale")
    p[L.P_KP1] = g("swashplate.kp1") * scale
    p[L.P_KP2] = g("swashplate.kp2") * scale
    p[L.P_THMIN] = g("swashplate.min_angle")
    p[L.P_THMAX] = g("swashplate.max_angle")
    p[L.P_SWFIXED] = 1.0 if circuit in ("valve-bench", "motor-needle") else 0.0
    p[L.P_KT] = g("dc_motor.torque_constant")
    p[L.P_KB] = g("dc_motor.back_emf")
    p[L.P_RES] = g("dc_motor.resistance")
    p[L.P_IND] = g("dc_motor.inductance")
    p[L.P_AMPMODE] = 0.0 if g("amplifier.mode") == "current" else 1.0
    p[L.P_KAMP] = g("amplifier.gain")
    p[L.P_KV] = g("amplifier.voltage_gain")
    p[L.P_IMAX] = g("amplifier.current_limit")
    p[L.P_VMAX] = g("amplifier.voltage_limit")
    p[L.P_VLIM] = 1.0 if g("amplifier.voltage_limited") == "yes" else 0.0
    p[L.P_TEMODEL] = 0.0 if g("amplifier.te_model") == "table" else 1.0
    p[L.P_TESCALE] = g("amplifier.te_scale")
    p[L.P_HASMOTOR] = 1.0 if has_motor else 0.0
    p[L.P_DM] = g("hydraulic_motor.displacement")
    p[L.P_JM] = g("hydraulic_motor.inertia") + (g("hydraulic_motor.flywheel_inertia") if scenario.flywheel else 0.0)
    p[L.P_BM] = g("hydraulic_motor.viscous")
    p[L.P_TFM] = g("hydraulic_motor.coulomb")
    p[L.P_TSM] = max(g("hydraulic_motor.static_friction"), g("hydraulic_motor.coulomb"))
    ov, qr, dp0 = g("relief.override"), g("relief.rated_flow"), g("relief.open_drop")
    p[L.P_HASRV2] = 1.0 if circuit == "full" else 0.0
    p[L.P_RV2SET] = scenario.backpressure
    p[L.P_RV2K] = relief_valve.conductance(scenario.backpressure, ov, qr, dp0)
    p[L.P_RV1SET] = g("relief.rv1_setting")
    p[L.P_RV1K] = relief_valve.conductance(g("relief.rv1_setting"), ov, qr, dp0)
    p[L.P_HASTR] = 1.0 if circuit in ("pump-relief", "valve-bench") else 0.0
    p[L.P_TRSET] = scenario.relief_setting
    p[L.P_TRK] = relief_valve.conductance(scenario.relief_setting, ov, qr, dp0)
    p[L.P_HASVALVE] = 1.0 if (circuit == "full" and scenario.bypass) or circuit == "valve-bench" else 0.0
    p[L.P_KA] = g("servo_valve.amp_gain")
    p[L.P_KQ] = g("servo_valve.flow_gain")
    p[L.P_ZETA] = g("servo_valve.damping")
    p[L.P_WN] = g("servo_valve.natural_freq")
    p[L.P_IRATED] = g("servo_valve.rated_current")
    p[L.P_PRATED] = g("servo_valve.rated_drop")
    p[L.P_PMIN] = g("servo_valve.pilot_min_pressure")
    p[L.P_PFULL] = g("servo_valve.pilot_full_pressure")
    p[L.P_PLAM] = g("servo_valve.laminar_drop")
    p[L.P_HASNEEDLE] = 1.0 if circuit == "motor-needle" else 0.0
    p[L.P_PSUP] = scenario.supply_pressure
    qmax = kqp * math.tan(g("swashplate.max_angle"))
    p[L.P_QSRCMAX] = qmax
    # needle fully open passes the pump's full flow with 10 % of the supply pressure across it
    p[L.P_CNMAX] = qmax / math.sqrt(max(0.1 * scenario.supply_pressure, 1e5))
    p[L.P_HASFLOWSRC] = 0.0
    p[L.P_FRICMODE] = 0.0 if scenario.friction == "exact" else 1.0
    p[L.P_FRICEPS] = scenario.friction_smoothing
    # derived constants (so the hot loop multiplies instead of dividing)
    p[L.P_INVJSW] = 1.0 / p[L.P_JSW]
    p[L.P_INVJM] = 1.0 / p[L.P_JM]
    p[L.P_NODEGAIN] = p[L.P_BETA] / p[L.P_VOL]
    p[L.P_RV2RES] = 1.0 / p[L.P_RV2K]
    p[L.P_INVSQRTPR] = 1.0 / math.sqrt(p[L.P_PRATED])
    p[L.P_PILOTINV] = 1.0 / (p[L.P_PFULL] - p[L.P_PMIN])
    # hose wall (plant.rhs): on the lines between pump and motor; the needle-valve test of
    # Section D.2 used a short pipe instead, so it has none
    p[L.P_CW] = g("line.wall_compliance") if circuit != "motor-needle" else 0.0
    p[L.P_INVTAUW] = 1.0 / g("line.wall_lag")
    p[L.P_INVIND] = 1.0 / p[L.P_IND]
    te_grid = te_curve(pset)
    cp_sw = swash_controller_params(pset)
    if circuit == "valve-bench":
        cp_by = flow_controller_params(pset, scenario.flow_gains, scenario.flow_filter)
    else:
        cp_by = bypass_controller_params(pset, scenario.bypass and circuit == "full", scenario.bypass_controller)
    return Circuit(p, te_grid, cp_sw, cp_by, circuit)


def stiff_time_constant(c: Circuit) -> float:
    """Shortest linear time constant [s] the fixed-step integrator must resolve (estimate)."""
    p = c.p
    cap = p[L.P_VOL] / p[L.P_BETA]
    taus = [cap / p[L.P_RV1K]]
    if p[L.P_CW] > 0.0:
        # node + wall: the fast eigenvalue is -(1 + C_w beta/V)/tau_w
        taus.append(1.0 / (p[L.P_INVTAUW] * (1.0 + p[L.P_CW] / cap)))
    if p[L.P_HASTR]:
        taus.append(cap / p[L.P_TRK])
    if p[L.P_HASRV2] and p[L.P_HASMOTOR]:
        # motor speed through the RV2 override slope: J / (D_m^2 / k)
        taus.append(p[L.P_JM] * p[L.P_RV2K] / p[L.P_DM] ** 2)
    if p[L.P_FRICMODE] == 1.0:
        if not p[L.P_SWFIXED]:
            taus.append(p[L.P_JSW] * p[L.P_FRICEPS] / max(p[L.P_TFC], 1e-12))
        if p[L.P_HASMOTOR]:
            slope = p[L.P_TFM] + 0.5 * p[L.P_RV2SET] * p[L.P_DM] * p[L.P_HASRV2]
            taus.append(p[L.P_JM] * p[L.P_FRICEPS] / max(slope, 1e-12))
    return min(taus)
