"""Imported once by the fork server of the local pool (:class:`hydrorig.batch.LocalPool`):
load hydrorig, Dask's worker and the compiled engine there, so that every worker forked from it
starts warm (no import, no numba cache load per worker or per restart)."""

import distributed  # noqa: F401 - the worker's own imports, done once

from .jobs import warm_up

WARM_S = warm_up()
