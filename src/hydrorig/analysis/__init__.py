"""Analysis toolkit: the thesis's own definitions (Section 2.5, 5.2, Appendices A, E).

Plain functions on numpy arrays, SI units, for simulated and measured data alike.
"""

from .calibration import FlowmeterFit, LinearFit, flowmeter_flow, flowmeter_sqrt_fit, linear_fit
from .efficiency import (
    average_over_repeats,
    efficiency_windows,
    relative_efficiency_flow,
    relative_efficiency_pointwise,
    relative_efficiency_ratio_of_means,
)
from .filters import lowpass
from .metrics import (
    LimitCycle,
    StepMetrics,
    has_limit_cycle,
    overshoot,
    percent_overshoot,
    ripple_band,
    rise_time,
    rms_ripple,
    settling_time,
    steady_state,
    steady_state_window,
    step_metrics,
    undershoot,
    zero_crossing_frequency,
)
from .spectrum import SOURCES, PeakAttribution, attribute_peaks, find_peaks_psd, one_sided_view, psd_e3, psd_welch

__all__ = [
    "steady_state",
    "steady_state_window",
    "rms_ripple",
    "rise_time",
    "overshoot",
    "percent_overshoot",
    "undershoot",
    "settling_time",
    "ripple_band",
    "StepMetrics",
    "step_metrics",
    "LimitCycle",
    "has_limit_cycle",
    "zero_crossing_frequency",
    "relative_efficiency_pointwise",
    "relative_efficiency_ratio_of_means",
    "relative_efficiency_flow",
    "average_over_repeats",
    "efficiency_windows",
    "psd_e3",
    "one_sided_view",
    "psd_welch",
    "find_peaks_psd",
    "PeakAttribution",
    "attribute_peaks",
    "SOURCES",
    "lowpass",
    "LinearFit",
    "linear_fit",
    "FlowmeterFit",
    "flowmeter_flow",
    "flowmeter_sqrt_fit",
]
