"""The component catalogue: every FMU the project builds, the component it wraps, what it bundles.

The one place these facts are written.  :mod:`cosim.model.system` takes the instance -> FMU map from
here, ``fmus/build.py`` builds :data:`FMUS` (and checks each ``fmus/<name>.py`` wraps the class named
here), the Makefile's FMU list is ``python fmus/build.py --names``, and the tests take their FMU names
from :data:`SYSTEM_FMUS`.  Plain data: importing this module imports nothing else.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Dict, Tuple


@dataclass(frozen=True)
class FMU:
    """One FMU of the project.

    Attributes
    ----------
    component : str
        ``module:Class`` of the plain-Python component it wraps.
    packages : tuple of str
        The ``src/`` packages bundled into it.
    requires : tuple of str
        Third-party packages the bundled code imports (pinned from ``constraints.txt`` when built).
    """

    component: str
    packages: Tuple[str, ...]
    requires: Tuple[str, ...]


#: FMU name (build/fmus/<name>.fmu, the class in fmus/<name>.py) -> what it is.
FMUS: Dict[str, FMU] = {
    "HmiPlant": FMU("plant.plant:Plant", ("interface", "plant"), ("numpy", "pymunk", "cffi")),
    "HmiAdmittance": FMU("controller.admittance:AdmittanceController", ("interface", "controller"),
                         ("numpy", "scipy")),
    "HmiPrepositioner": FMU("controller.prepositioner:Prepositioner", ("interface", "controller"),
                            ("numpy", "scipy")),
    "HmiUser": FMU("user_model.user:UserModel", ("interface", "user_model"), ("numpy",)),
    "HmiTarget": FMU("environment.environment:TargetEnvironment", ("interface", "environment"), ("numpy",)),
    "HmiUserReplay": FMU("user_model.replay:ReplayUser", ("interface", "user_model"), ("numpy",)),
}

#: SSD instance name -> FMU name: the components of the closed loop, in SSD order.
INSTANCES: Dict[str, str] = {
    "UserModel": "HmiUser",
    "Plant": "HmiPlant",
    "Admittance": "HmiAdmittance",
    "Prepositioner": "HmiPrepositioner",
    "Target": "HmiTarget",
}

#: The FMUs of the closed loop (HmiUserReplay is a vendor's drop-in for HmiUser, see vendor_swap).
SYSTEM_FMUS: Tuple[str, ...] = tuple(dict.fromkeys(INSTANCES.values()))


def fmu_class(name: str):
    """The plain-Python component class FMU ``name`` wraps."""
    mod, cls = FMUS[name].component.split(":")
    return getattr(importlib.import_module(mod), cls)
