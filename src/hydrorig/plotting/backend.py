"""matplotlib, set up once for the package's figures (Agg backend, the thesis-like style).

matplotlib is imported on first use, not at the top of any module: it costs about half a
second, and neither ``import hydrorig`` nor the CLI's start should pay for a figure they do
not draw.
"""

from __future__ import annotations

__all__ = ["pyplot"]


def pyplot():
    """matplotlib.pyplot with the Agg backend and the package's style."""
    import matplotlib  # lazy: see the module's docstring

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update(
        {
            "font.size": 9,
            "axes.grid": True,
            "grid.alpha": 0.3,
            "lines.linewidth": 1.1,
            "savefig.dpi": 120,
            "figure.dpi": 100,
        }
    )
    return plt
