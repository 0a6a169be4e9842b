"""Start values that follow from the walk stay consistent when a run's parameters change.

The user model's path decides where the end-effector and the PPU start and what the prepositioner
and the target environment are told (:func:`cosim.model.scenarios.derived_parameters`).  A run changed from
the command line (``--param``) or by a study re-derives every one of those start values
(:func:`reconcile`); a run whose start values contradict the walk (an override of a derived
parameter, a hand-edited archive) is refused with one error naming them, unless the caller allows it
explicitly (``--allow-inconsistent``).

The check applies to the project's closed loop (components ``UserModel`` from ``HmiUser.fmu``,
``Plant``, ``Admittance``, ``Prepositioner``, ``Target``); a system with a swapped user model (a
vendor's, or the replay FMU) is left as it is.
"""
from __future__ import annotations

import math
from typing import Dict, List, Mapping, Tuple

from ..errors import CosimError
from ..ssp.read import SystemDescription

#: Parameters the derivation reads, by component: a change to one of them re-derives the start values.
SOURCES = {"UserModel": None, "Prepositioner": ("r_opt",), "Target": ("mapping",)}
_COMPONENTS = ("UserModel", "Plant", "Admittance", "Prepositioner", "Target")
_TOL = 1e-9


def applies(desc: SystemDescription) -> bool:
    """Whether ``desc`` is the project's closed loop with the walking-user FMU."""
    comps = desc.components
    return (all(c in comps for c in _COMPONENTS)
            and str(comps["UserModel"].source).replace("\\", "/").endswith("HmiUser.fmu"))


def _effective(desc: SystemDescription) -> Dict[str, object]:
    """Every parameter's value as the run will use it: bound/overridden, else the signal table's start."""
    from ..model import system

    out: Dict[str, object] = {}
    for inst in _COMPONENTS:
        for s in system.component_class(inst).SIGNALS:
            if s.causality == "parameter":
                out[f"{inst}.{s.name}"] = s.start
        for k, v in desc.components[inst].parameters.items():
            out[f"{inst}.{k}"] = v
    return out


def _differs(a, b) -> bool:
    if isinstance(a, float) or isinstance(b, float):
        try:
            a, b = float(a), float(b)
        except (TypeError, ValueError):
            return True
        return not (abs(a - b) <= _TOL * max(1.0, abs(a), abs(b))) and not (math.isnan(a) and math.isnan(b))
    return a != b


def _touches_sources(overrides: Mapping[str, Mapping[str, object]]) -> bool:
    for comp, names in overrides.items():
        if comp in SOURCES and (SOURCES[comp] is None or any(n in SOURCES[comp] for n in names)):
            return True
    return False


def inconsistencies(params: Mapping[str, object]) -> List[Tuple[str, object, object]]:
    """``(name, value, derived value)`` of every start value that contradicts the walk in ``params``."""
    from ..model.scenarios import derived_parameters

    derived = derived_parameters(params)
    return [(k, params.get(k), v) for k, v in derived.items() if _differs(params.get(k), v)]


def reconcile(desc: SystemDescription, overrides: Mapping[str, Mapping[str, object]],
              allow_inconsistent: bool = False) -> List[str]:
    """Re-derive the dependent start values after ``overrides`` and refuse a run that contradicts them.

    Parameters
    ----------
    desc : SystemDescription
        The system with the overrides already applied (:func:`cosim.engine.master.apply_overrides`).
    overrides : mapping
        ``{Component: {name: value}}`` as given (typed or not); a derived parameter named here is
        kept as given (and then checked), every other derived one is re-derived when a parameter
        the derivation reads was overridden.
    allow_inconsistent : bool
        Run even if start values contradict the walk (they are then kept as given).

    Returns
    -------
    list of str
        The ``Component.parameter`` names that were re-derived.

    Raises
    ------
    CosimError
        Naming each inconsistent start value with its value and the derived one, unless
        ``allow_inconsistent``.
    """
    from interface import ParameterError

    from ..model.scenarios import derived_parameters

    if not applies(desc):
        return []
    params = _effective(desc)
    explicit = {f"{c}.{n}" for c, names in overrides.items() for n in names}
    try:
        derived = derived_parameters(params)
    except (ParameterError, ValueError, TypeError):
        return []   # the user model refuses its parameters itself, naming them, when it is instantiated
    changed = []
    if _touches_sources(overrides):
        for k, v in derived.items():
            if k in explicit:
                continue
            inst, name = k.split(".", 1)
            if _differs(params.get(k), v):
                changed.append(k)
            desc.components[inst].parameters[name] = v
            params[k] = v
    bad = [(k, params.get(k), v) for k, v in derived.items() if _differs(params.get(k), v)]
    if bad and not allow_inconsistent:
        listed = ", ".join(f"{k} = {val!r} (the walk gives {d!r})" for k, val, d in bad)
        raise CosimError(f"inconsistent start values: {listed}; change the walk's parameters "
                         f"(they re-derive these) or pass --allow-inconsistent")
    return changed
