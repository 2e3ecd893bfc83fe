"""``hydrorig dashboard``: a live virtual rig in the browser (Panel and Bokeh).

:mod:`.model` turns the page's fields into a scenario and runs it, :mod:`.schematic` draws the
circuit, :mod:`.export` writes the run's data, figure and TOML files, :mod:`.app` is the page.
Only :mod:`.app` needs the web library (the ``dashboard`` extra).
"""

from __future__ import annotations

from .app import serve as _serve


def serve(port: int = 5006, params: str | None = None, open_browser: bool = True, **kwargs) -> None:
    """Serve the dashboard on http://127.0.0.1:``port``/ until interrupted (Ctrl+C).

    Parameters
    ----------
    port : int
        The TCP port on 127.0.0.1 (a port number, no unit).
    params : str, optional
        The parameter set the page starts with: a shipped set's name or a TOML file
        (default ``thesis-calibrated``).
    open_browser : bool
        Open the page in the web browser (:mod:`webbrowser`) once the server listens.
    **kwargs
        Passed on to :func:`hydrorig.dashboard.app.serve` (``address``, ``warm``).
    """
    _serve(port=port, params=params, open_browser=open_browser, **kwargs)


__all__ = ["serve"]
