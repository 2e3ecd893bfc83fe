"""Controller parameter arrays for the compiled loop, from a parameter set and a scenario."""

from __future__ import annotations

import numpy as np

from . import layout as C

_BYPASS_CODE = {"resettable-pid": C.BY_RESETTABLE, "resettable-pi": C.BY_RESETTABLE,
                "pid": C.BY_PID, "pi": C.BY_PID, "p": C.BY_PID}
SCHEDULE_MAX_PRESSURE = 13.8e6  # Pa; Table 3.3's range


def swash_controller_params(pset) -> np.ndarray:
    """[kind, Eq 3.2-3.4 coefficients, fixed gains, filter, limit, ...] in SI (V/rad, Pa)."""
    cp = np.zeros(C.N_SW)
    cp[C.SW_KIND] = C.SW_SCHEDULED if pset["swash_controller.kind"] == "scheduled" else C.SW_PID
    cp[C.SW_KPA] = pset["swash_controller.kp_a"]
    cp[C.SW_KPB] = pset["swash_controller.kp_b"]
    cp[C.SW_KIA] = pset["swash_controller.ki_a"]
    cp[C.SW_KIB] = pset["swash_controller.ki_b"]
    cp[C.SW_KDC2] = pset["swash_controller.kd_c2"]
    cp[C.SW_KDC1] = pset["swash_controller.kd_c1"]
    cp[C.SW_KDC0] = pset["swash_controller.kd_c0"]
    cp[C.SW_KP] = pset["swash_controller.kp"]
    cp[C.SW_KI] = pset["swash_controller.ki"]
    cp[C.SW_KD] = pset["swash_controller.kd"]
    cp[C.SW_TF] = pset["swash_controller.derivative_filter"]
    cp[C.SW_UMAX] = pset["swash_controller.output_limit"]
    cp[C.SW_PMAX] = SCHEDULE_MAX_PRESSURE
    cp[C.SW_FFNOM] = 1.0 if pset["swash_controller.feedforward_pressure"] == "nominal" else 0.0
    return cp


def bypass_controller_params(pset, enabled: bool, kind: str = "default") -> np.ndarray:
    """[kind, Kp, Ki, Kd, filter, limit] of the bypass controller (Table 4.1, Figure 4.9)."""
    cp = np.zeros(C.N_BY)
    k = pset["bypass_controller.kind"] if kind == "default" else kind
    cp[C.BY_KIND] = _BYPASS_CODE[k] if enabled else C.BY_NONE
    cp[C.BY_KP] = pset["bypass_controller.kp"]
    cp[C.BY_KI] = 0.0 if k == "p" else pset["bypass_controller.ki"]
    cp[C.BY_KD] = pset["bypass_controller.kd"] if k.endswith("pid") else 0.0
    cp[C.BY_TF] = pset["bypass_controller.derivative_filter"]
    cp[C.BY_UMAX] = pset["bypass_controller.output_limit"]
    return cp


def flow_controller_params(pset, gains: tuple[float, float, float], derivative_filter: float = float("nan")) -> np.ndarray:
    """The valve bench's flow PID (Section 4.2.1): gains in V/(m^3/s), V/m^3, V s^2/m^3;
    ``derivative_filter`` [s] (nan: the set's ``bypass_controller.derivative_filter``)."""
    cp = np.zeros(C.N_BY)
    cp[C.BY_KIND] = C.BY_FLOW_PID
    cp[C.BY_KP], cp[C.BY_KI], cp[C.BY_KD] = gains
    cp[C.BY_TF] = pset["bypass_controller.derivative_filter"] if np.isnan(derivative_filter) else derivative_filter
    cp[C.BY_UMAX] = pset["bypass_controller.output_limit"]
    return cp
