"""FMI 2.0 co-simulation export: the circuit, its controllers and the 1 kHz loop as an FMU.

``hydrorig export fmu`` (:func:`hydrorig.fmu.export.export_fmu`) writes an FMU whose C code is
generated from the same declarations the engine runs (see ``docs/fmu.md``).
"""

from .export import export_fmu as _export
from .generate import ExportError

__all__ = ["ExportError", "export_fmu"]


def export_fmu(*args, **kwargs):
    """Write an FMI 2.0 co-simulation FMU: see :func:`hydrorig.fmu.export.export_fmu` for the
    parameters (imported on first use, so that ``import hydrorig.fmu`` stays light)."""
    return _export(*args, **kwargs)
