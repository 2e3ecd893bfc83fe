"""The figures the report, the CLI, the experiments and the identifications draw (PNG, atomic).

Below the report's assembly (:mod:`hydrorig.report` puts the figures into the HTML and scores
the claims; this package only draws): :mod:`~hydrorig.plotting.figures` (time histories of a
run, Figure 5.2's layout), :mod:`~hydrorig.plotting.plots` (metric and time panels, the PNG
writer and its metadata), :mod:`~hydrorig.plotting.published` (the thesis's published values
drawn on a figure), :mod:`~hydrorig.plotting.identify` (fit-versus-data figures of the
identifications).  matplotlib is imported when a figure is drawn
(:func:`~hydrorig.plotting.backend.pyplot`), never at import time.
"""

from .figures import plot_run
from .plots import metric_panels, read_meta, save, time_panels

__all__ = ["plot_run", "metric_panels", "time_panels", "save", "read_meta"]
