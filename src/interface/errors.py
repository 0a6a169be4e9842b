"""Errors raised by components; the FMU faces report them with a log line naming the variable and value,
as fmi2Discard (an input) or fmi2Fatal (a parameter): the status table in ``docs/design.md``."""
from __future__ import annotations


class ComponentError(Exception):
    """Base class of every error a component raises on bad input."""


class ParameterError(ComponentError, ValueError):
    """A parameter (or a combination of parameters) is invalid.

    Parameters
    ----------
    name : str
        Variable name(s) involved, e.g. ``"l1"`` or ``"l1, l2"``.
    value : object
        The offending value(s).
    reason : str
        What is wrong, in words a user understands.
    """

    def __init__(self, name: str, value, reason: str):
        self.name, self.value, self.reason = name, value, reason
        super().__init__(f"parameter {name} = {value!r}: {reason}")


class InputError(ComponentError, ValueError):
    """An input carries a value the component cannot use (NaN, inf)."""

    def __init__(self, name: str, value, reason: str = "input must be finite"):
        self.name, self.value, self.reason = name, value, reason
        super().__init__(f"input {name} = {value!r}: {reason}")
