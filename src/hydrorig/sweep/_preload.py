"""Imported once by the fork server of the local pool: load the compiled engine there, so that
every worker forked from it starts warm (no import, no numba cache load per worker)."""

from .worker import warm_up

WARM_S = warm_up()
