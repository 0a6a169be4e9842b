"""Shared interface machinery: the signal table type, the component base, the errors."""
from .component import Component
from .errors import ComponentError, InputError, ParameterError
from .signals import UNITS, Signal, by_causality, flatten

__all__ = ["Component", "ComponentError", "InputError", "ParameterError", "Signal", "UNITS",
           "by_causality", "flatten"]
