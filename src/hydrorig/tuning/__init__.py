"""Controller design tools (thesis Sections 2.5, 3.1-3.2, 4.3.1, 5.3; Appendix B.3).

- critical gain and frequency of a P loop, two ways: by simulation with bisection and a
  limit-cycle classifier (:func:`critical_gain_simulated`), and by linearising the compiled
  plant with the 1 kHz sample-and-hold (:func:`pump_critical_gain`, :func:`linearize_pump`,
  exportable to python-control with ``LinearPlant.to_control()``);
- Ziegler-Nichols designs (:func:`ziegler_nichols`, Eqs 2.7-2.9, and Table 4.1's P/PI);
- gain schedules in the form of Eqs 3.2-3.4 (:func:`fit_schedule`, ``Schedule.overrides()``);
- T_e(P) identification from critical gains (:func:`identify_te`) and Eq 3.1 (:func:`fit_eq31`);
- the bypass loop of Section 4.3.1 (:func:`bypass_critical_gain_linear`);
- the amplifier gain calibration (:func:`calibrate_amplifier_gain`, docs/conventions.md, timing).

Gains: SI inside (V/rad, V/(rad/s)); ``CriticalGain.kcr_deg`` and the ZN/schedule helpers in
the thesis's V/deg where stated.  See docs/tuning.md.
"""

from .bypass import bypass_critical_gain_linear, bypass_critical_gain_simulated, bypass_designs, thesis_bypass_designs
from .linear import (
    DEFAULT_ANGLE,
    CriticalGain,
    LinearPlant,
    OperatingPoint,
    bypass_operating_point,
    calibrate_amplifier_gain,
    critical_gain_continuous,
    critical_gain_discrete,
    critical_gain_linear,
    full_operating_point,
    linearize,
    linearize_bypass,
    linearize_full_swash,
    linearize_pump,
    pump_critical_gain,
    pump_operating_point,
)
from .oscillation import Oscillation, classify_oscillation
from .reference import parse_pressures, table_3_1_at, table_3_2_at, table_3_3_at
from .schedule import (
    Schedule,
    compare_curves,
    design_schedule,
    fit_schedule,
    schedule_from_designs,
    schedule_from_pset,
    thesis_schedule,
)
from .simulation import SimulationSetup, critical_gain_simulated, run_pump_p
from .te import (
    EQ31_PRINTED,
    TeEstimate,
    eq31_vs_table_3_2,
    eval_eq31,
    fit_eq31,
    identify_te,
    identify_te_table,
    kcr_of_te,
    te_sensitivity,
)
from .zn import Design, pcr_from_table_3_3, table_3_3_designs, table_4_1_designs, ziegler_nichols, zn_all

__all__ = [
    "DEFAULT_ANGLE",
    "CriticalGain",
    "LinearPlant",
    "OperatingPoint",
    "bypass_operating_point",
    "calibrate_amplifier_gain",
    "critical_gain_continuous",
    "critical_gain_discrete",
    "critical_gain_linear",
    "full_operating_point",
    "linearize",
    "linearize_bypass",
    "linearize_full_swash",
    "linearize_pump",
    "pump_critical_gain",
    "pump_operating_point",
    "Oscillation",
    "classify_oscillation",
    "SimulationSetup",
    "critical_gain_simulated",
    "run_pump_p",
    "Design",
    "ziegler_nichols",
    "zn_all",
    "pcr_from_table_3_3",
    "table_3_3_designs",
    "table_4_1_designs",
    "Schedule",
    "fit_schedule",
    "schedule_from_designs",
    "schedule_from_pset",
    "thesis_schedule",
    "compare_curves",
    "design_schedule",
    "TeEstimate",
    "identify_te",
    "identify_te_table",
    "kcr_of_te",
    "te_sensitivity",
    "fit_eq31",
    "eval_eq31",
    "EQ31_PRINTED",
    "eq31_vs_table_3_2",
    "bypass_critical_gain_linear",
    "bypass_critical_gain_simulated",
    "bypass_designs",
    "thesis_bypass_designs",
    "parse_pressures",
    "table_3_1_at",
    "table_3_2_at",
    "table_3_3_at",
]
