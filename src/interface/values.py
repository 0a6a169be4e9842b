"""The one codec of FMI values: coerce a value to an FMI type, parse text, format text.

Every reader and writer of parameter values uses it (the component constructor, the SSP reader and
writer, ``--param`` overrides, study files, the CSV of third-party runs), so they agree on one rule:

* Real: a number (int or float, not a bool) or its text; ``repr`` when written, so it reads back
  bit for bit.
* Integer: an integer, a float without fraction, or its decimal text (not a bool).
* Boolean: ``True``/``False``, the integers 0 and 1, or the text ``true``/``false``/``1``/``0``
  (any case, surrounding blanks ignored: the ``xs:boolean`` of the SSP schema); anything else
  ("yes", 2, "") is refused.  Written ``true``/``false`` in XML and overrides, ``1``/``0`` in CSV.
* String: any value, as ``str``.

Refusals raise :class:`ValueError`; the callers turn it into their own error naming the variable.
"""
from __future__ import annotations

_BOOLEAN_TEXT = {"true": True, "1": True, "false": False, "0": False}


def coerce(type_: str, value):
    """``value`` (a Python value or its text) as FMI type ``type_``.

    Raises
    ------
    ValueError
        When ``value`` is not a valid ``type_`` (see the module docstring for the rules).
    """
    if isinstance(value, str) and type_ != "String":
        return parse(type_, value)
    if type_ == "Real":
        if isinstance(value, bool):
            raise ValueError(f"{value!r} is not a valid Real")
        return float(value)
    if type_ == "Integer":
        if isinstance(value, bool) or (isinstance(value, float) and not value.is_integer()):
            raise ValueError(f"{value!r} is not a valid Integer")
        return int(value)
    if type_ == "Boolean":
        if isinstance(value, bool):
            return value
        try:
            if value in (0, 1):
                return bool(value)
        except TypeError:
            pass
        raise ValueError(f"{value!r} is not a valid Boolean")
    if type_ == "String":
        return str(value)
    raise ValueError(f"unknown FMI type {type_!r}")


def parse(type_: str, text: str):
    """The value of FMI type ``type_`` written as ``text`` (XML attribute, override, CSV cell)."""
    if type_ == "Real":
        return float(text)
    if type_ == "Integer":
        return int(text)
    if type_ == "Boolean":
        b = _BOOLEAN_TEXT.get(text.strip().lower())
        if b is None:
            raise ValueError(f"{text!r} is not a valid Boolean (true, false, 1 or 0)")
        return b
    if type_ in ("String", "Enumeration"):
        return text
    raise ValueError(f"unknown FMI type {type_!r}")


def format_value(type_: str, value) -> str:
    """``value`` as the text an SSP file or a ``--param`` override holds (reads back exactly)."""
    value = coerce(type_, value)
    if type_ == "Real":
        return repr(value)
    if type_ == "Boolean":
        return "true" if value else "false"
    return str(value)


def csv_cell(type_: str, value) -> str:
    """``value`` as a cell of a result CSV: ``repr`` floats, decimal integers, Booleans 1/0."""
    value = coerce(type_, value)
    if type_ == "Boolean":
        return "1" if value else "0"
    return repr(value) if type_ == "Real" else str(value)
