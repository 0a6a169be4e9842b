"""Named values of the Integer parameters that select a behaviour (method, start-up, path kind...).

Each such parameter has one :class:`Code` enumeration next to its signal table; its members carry
their meaning, and the signal's description, ``min`` and ``max``, the scenarios, the command-line
choices and the tests are derived from it, so adding a value is one edit (a new member) plus the
code that implements it.  Members compare equal to their integers (``IntEnum``), so a parameter
read from an FMU, an ``.ssv`` file or a study (a plain ``int``) compares with them directly.
"""
from __future__ import annotations

from enum import IntEnum


class Code(IntEnum):
    """Base of the named values of one Integer parameter.

    A member is declared ``NAME = value, "meaning"`` (optionally ``, "short title"``).
    """

    def __new__(cls, value: int, doc: str, title: str = ""):
        obj = int.__new__(cls, value)
        obj._value_ = value
        obj.doc = doc
        obj.title = title or doc
        return obj

    @classmethod
    def describe(cls, sep: str = ", ") -> str:
        """``"0 = meaning, 1 = meaning"``: the values for a signal description."""
        return sep.join(f"{m.value} = {m.doc}" for m in cls)

    @classmethod
    def listing(cls) -> str:
        """``"0, 1, 2 or 3"``: the values for an error message."""
        vals = [str(m.value) for m in cls]
        return vals[0] if len(vals) == 1 else ", ".join(vals[:-1]) + " or " + vals[-1]

    @classmethod
    def bounds(cls):
        """``(min, max)`` of the values, as plain ints (the signal's range)."""
        return int(min(cls)), int(max(cls))

    @property
    def key(self) -> str:
        """The lower-case member name (``"virtual"``): scenario names, command-line choices."""
        return self.name.lower()
