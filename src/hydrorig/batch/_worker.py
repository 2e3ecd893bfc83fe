"""Dask worker preload of the local pool: the parent handles Ctrl-C (it cancels the queued work
and stops the pool), so a worker process ignores SIGINT instead of dying half-way."""

import signal
import threading


def dask_setup(worker) -> None:  # called by Dask in the worker process
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
