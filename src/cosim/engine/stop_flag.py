"""A stop request the master's C loop reads between steps without calling Python.

``cosim run`` sets it from its SIGINT/SIGTERM handler; the master polls it between steps
(:meth:`cosim.engine.master.Master.run`).  Called, it says whether a stop was asked, so it
is also an ordinary ``should_stop`` for the Python loop; the C loop (:mod:`.cloop`) reads
the integer behind :attr:`address` after every step instead of calling back into Python.
"""
from __future__ import annotations

import ctypes


class StopFlag:
    """An integer flag in C memory: 0 until :meth:`set`."""

    def __init__(self):
        self._flag = ctypes.c_int(0)

    def set(self) -> None:
        self._flag.value = 1

    def __call__(self) -> bool:
        return bool(self._flag.value)

    @property
    def address(self) -> int:
        """Where the C loop reads the flag."""
        return ctypes.addressof(self._flag)
