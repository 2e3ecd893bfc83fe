"""The one error a bad sweep file (or a sweep that cannot run) raises."""

from __future__ import annotations

from ..params import ParameterError


class SweepError(ParameterError):
    """A sweep file or sweep run that cannot be used: names the file, the key and what is allowed.

    A subclass of :class:`hydrorig.ParameterError` (and so of ``ValueError``): the CLI reports
    it as one line and exits with status 2; nothing already written is touched.
    """
