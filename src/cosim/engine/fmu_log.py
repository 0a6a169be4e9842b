"""FMU log messages: formatted with their printf-style arguments, kept with instance, category and status.

The FMI 2.0 logger callback is variadic (``logger(env, instance, status, category, message, ...)``,
``message`` a printf format).  ctypes cannot receive variadic arguments, so a Python callback
alone would see the bare format (a literal ``%s``).  fmpy ships a native proxy for this
(``fmpy.logging.addLoggerProxy``): it puts its own C function into the callback structure, which
formats the message with ``vsnprintf`` and calls the Python logger with the result.  The proxy
keeps **one** Python logger per process (a static variable), so every structure made here
installs the same dispatcher, :func:`_dispatch`, which routes each message by the structure's
``componentEnvironment`` (a key per FMU instance) to that instance's sink.

Levels, in the order of :data:`STATUSES`: ``--log-level warning`` shows Warning and above.
"""
from __future__ import annotations

import itertools
import sys
from dataclasses import dataclass
from typing import Callable, Dict, Optional

#: fmi2Status values, in order (fmi2OK = 0 ... fmi2Pending = 5).
STATUSES = ("ok", "warning", "discard", "error", "fatal", "pending")
#: ``--log-level`` choices: the lowest status shown (``none`` shows nothing).
LEVELS = ("ok", "warning", "discard", "error", "fatal", "none")


@dataclass(frozen=True)
class LogMessage:
    """One message an FMU logged."""

    instance: str
    status: int
    category: str
    text: str

    @property
    def status_name(self) -> str:
        return STATUSES[self.status] if 0 <= self.status < len(STATUSES) else f"status {self.status}"

    def line(self) -> str:
        """``[error] Plant (logStatusError): parameter l1 = -1 ...``"""
        return f"[{self.status_name}] {self.instance} ({self.category or '-'}): {self.text}"


def level_index(level: str) -> int:
    """Position of a ``--log-level`` name (``none`` is past every status)."""
    try:
        return LEVELS.index(level)
    except ValueError:
        from ..errors import CosimError

        raise CosimError(f"unknown log level {level!r}; choose one of {', '.join(LEVELS)}") from None


def _text(x) -> str:
    if x is None:
        return ""
    return x.decode("utf-8", "replace") if isinstance(x, bytes) else str(x)


_SINKS: Dict[int, Callable[[LogMessage], None]] = {}
_KEYS = itertools.count(1)


def _dispatch(env, instance, status, category, message):
    msg = LogMessage(_text(instance), int(status), _text(category), _text(message))
    sink = _SINKS.get(env or 0)
    if sink is None:  # a structure not made here (fmpy's default callbacks): print as fmpy does
        print(msg.line(), file=sys.stderr)
        return
    try:
        sink(msg)
    except Exception:  # never raise into the FMU's C code
        pass


_LOGGER = None


def formats_messages(generation_tool: Optional[str]) -> bool:
    """Whether an FMU's messages are printf formats (FMI 2.0), or plain text.

    pythonfmu 0.7.0's C++ layer hands its Python message to the logger *as the format*,
    unescaped: a ``%`` in it (a file name, a parameter value) would make ``vsnprintf`` read
    arguments that are not there and crash the process.  Its FMUs (``generationTool="PythonFMU
    ..."``) are therefore logged without the formatting proxy, their text as it comes; every
    other FMU follows the standard.
    """
    return not (generation_tool or "").startswith("PythonFMU")


def callbacks(sink: Callable[[LogMessage], None], formatted: bool = True):
    """A callback structure whose log messages, formatted, go to ``sink``.

    Parameters
    ----------
    sink : callable
        Called with a :class:`LogMessage` for every message the FMU logs.
    formatted : bool
        Format the messages with their arguments (fmpy's native proxy); False for FMUs whose
        messages are plain text (:func:`formats_messages`).

    Returns
    -------
    (fmpy.fmi2.fmi2CallbackFunctions, int)
        The structure (keep it alive as long as the FMU instance) and its key for :func:`release`.
    """
    global _LOGGER
    from ctypes import byref

    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                           fmi2CallbackLoggerTYPE, calloc, free)

    if _LOGGER is None:
        _LOGGER = fmi2CallbackLoggerTYPE(_dispatch)
    key = next(_KEYS)
    _SINKS[key] = sink
    cb = fmi2CallbackFunctions()
    cb.logger = _LOGGER
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    cb.componentEnvironment = key
    if formatted:
        try:
            from fmpy.logging import addLoggerProxy

            addLoggerProxy(byref(cb))
        except Exception:  # pragma: no cover - no proxy for this platform: messages stay unformatted
            pass
    return cb, key


def release(key: Optional[int]) -> None:
    """Forget the sink of a structure made by :func:`callbacks` (after the instance is freed)."""
    if key is not None:
        _SINKS.pop(key, None)
