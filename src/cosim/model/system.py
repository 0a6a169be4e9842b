"""The closed loop: which components exist and how their signals are wired.

This is the one place that says which output feeds which input; the SSD in
``ssp/`` and the direct runner are generated from it.  Connector names are the
component signal names (``src/*/signals.py``), so a connection joins two
signals of the same name unless :data:`WIRING` says otherwise.
"""
from __future__ import annotations

from typing import Dict, List, Tuple

from .catalog import FMUS, INSTANCES, fmu_class

#: instance name in the SSD -> FMU name (build/fmus/<FMU>.fmu) and component class (from :mod:`.catalog`).
COMPONENTS: Dict[str, Tuple[str, str]] = {inst: (fmu, FMUS[fmu].component) for inst, fmu in INSTANCES.items()}


#: Gauss-Seidel order: the user acts, the environment and the controllers react, the plant moves last.
GAUSS_SEIDEL_ORDER: Tuple[str, ...] = ("UserModel", "Target", "Admittance", "Prepositioner", "Plant")


def _xy(*names: str) -> List[str]:
    return [f"{n}_{c}" for n in names for c in "xy"]


#: (source component, signals, destination component); same signal name on both ends.
WIRING: List[Tuple[str, List[str], str]] = [
    ("UserModel", _xy("F_U", "x_head"), "Plant"),
    ("UserModel", _xy("x_head_meas") + ["head_valid"], "Prepositioner"),
    ("Plant", _xy("x_E", "v_E"), "UserModel"),
    ("Plant", _xy("x_E", "v_E", "F_H", "v_L"), "Admittance"),
    ("Plant", ["M_arm_xx", "M_arm_xy", "M_arm_yy"], "Admittance"),
    ("Plant", _xy("x_E", "v_E", "x_L", "v_L"), "Prepositioner"),
    ("Plant", _xy("x_E", "v_E"), "Target"),
    ("Target", _xy("F_ref", "e_drift"), "Admittance"),
    ("Admittance", _xy("F_E_cmd"), "Plant"),
    ("Prepositioner", _xy("F_L_cmd"), "Plant"),
]


def connections() -> List[Tuple[str, str, str, str]]:
    """All connections as (start element, start connector, end element, end connector)."""
    return [(src, sig, dst, sig) for src, sigs, dst in WIRING for sig in sigs]


def component_class(instance: str):
    """The plain-Python class behind an SSD component instance."""
    return fmu_class(INSTANCES[instance])
