"""Python half of the project's FMI 2.0 layer (the C half is ``fmus/native/hmi_fmi2.c``).

Bundled unchanged into every FMU (``resources/hmi_fmu_face.py``).  The C layer
holds every value in typed C buffers and answers fmi2Get/fmi2Set itself; it
enters Python only here:

* ``Face(resources, instance_name, guid)`` in ``fmi2Instantiate``: reads
  ``resources/hmi_fmu.json`` (written by ``fmus/build.py``), checks the GUID,
  imports the FMU script and hands the C layer the signal table
  (:attr:`Face.table`, value reference = position in ``SIGNALS``), the default
  step size and the accepted step-size range;
* :meth:`Face.build` in ``fmi2ExitInitializationMode``: the component from the
  parameters (the component validates them and raises
  :class:`interface.ComponentError`, which the C layer reports as fmi2Error);
* ``component.step(t, h)`` in ``fmi2DoStep`` (:meth:`Face.step_function`), called
  by the C layer directly after it has checked the step size and the inputs and set
  them as attributes (a ``ComponentError`` raised in the step becomes fmi2Discard);
* :meth:`Face.save` / :meth:`Face.load` in the FMU state calls: a pickle of
  the whole component (pymunk spaces, random generators included).
"""
from __future__ import annotations

import importlib.util
import json
import math
import os
import pickle

from interface import Component, ComponentError

TYPE_CODES = {"Real": 0, "Integer": 1, "Boolean": 2, "String": 3}
CAUSALITY_CODES = {"parameter": 0, "input": 1, "output": 2}
META = "hmi_fmu.json"


class FaceError(Exception):
    """The FMU's resources do not describe a loadable FMU (wrong GUID, missing script)."""


def signal_table(signals) -> tuple:
    """``(name, type code, causality code, start, min, max)`` per signal, in value-reference order."""
    return tuple((s.name, TYPE_CODES[s.type], CAUSALITY_CODES[s.causality], s.start,
                  None if s.min is None else float(s.min), None if s.max is None else float(s.max))
                 for s in signals)


def on_grid(value: float, h: float) -> float:
    """``value`` snapped to the nearest multiple of ``h`` when it is within 1e-6 h of it.

    The C layer does the same operations (``on_grid`` in ``hmi_fmi2.c``: round half to
    even, ``n * h``).  Masters represent time differently: libcosim counts integer
    nanoseconds, Ecos accumulates ``t += h``, ours computes ``t0 + k h``; snapping makes
    every master that steps on the grid drive the components with the same doubles.
    """
    n = round(value / h)
    return n * h if abs(value - n * h) <= 1e-6 * h else value


class Face:
    """What the C layer needs to know of one FMU instance.

    Parameters
    ----------
    resources : str
        The FMU's resources folder (decoded from the resource-location URI).
    instance_name : str
        The FMI instance name.
    guid : str
        The GUID the importer read from ``modelDescription.xml``.

    Raises
    ------
    FaceError
        When the GUID is not this FMU's or the resources are incomplete.
    """

    component_error = ComponentError

    def __init__(self, resources: str, instance_name: str, guid: str):
        meta_path = os.path.join(resources, META)
        try:
            with open(meta_path, encoding="utf-8") as f:
                meta = json.load(f)
        except (OSError, ValueError) as err:
            raise FaceError(f"{meta_path}: {err}") from None
        if guid != meta["guid"]:
            raise FaceError(f"fmuGUID {guid!r} is not this FMU's GUID {meta['guid']!r} "
                            "(the modelDescription.xml and the resources come from different builds)")
        script = os.path.join(resources, meta["script"])
        if not os.path.isfile(script):
            raise FaceError(f"{script} is missing")
        spec = importlib.util.spec_from_file_location(f"_hmi_fmu_{meta['model']}", script)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        self.instance_name = instance_name
        self.resources = resources
        factory = getattr(module, "component", None)
        self.component = factory(resources) if factory else module.COMPONENT
        self.table = signal_table(self.component.SIGNALS)
        self.step_size = float(meta["step_size"])
        self.min_step = float(meta["min_step"])
        self.max_step = float(meta["max_step"])
        #: steps between two pickles of the component in the C layer's step journal (0: none)
        self.journal_steps = int(meta.get("journal_steps", 4096))
        if not (0 < self.min_step <= self.step_size <= self.max_step < math.inf):
            raise FaceError(f"{meta_path}: inconsistent step sizes {meta}")

    def build(self, params: dict):
        """The component from the parameter values (raises ComponentError on invalid ones)."""
        return self.component(**params)

    @staticmethod
    def step_function(model):
        """What ``fmi2DoStep`` calls: ``model.step`` when the component keeps the base class's
        ``do_step``, whose checks (step size positive and finite, Real inputs finite) the C layer
        has already made, more strictly (declared ranges), before calling; else ``model.do_step``.
        """
        if type(model).do_step is Component.do_step:
            return model.step
        return model.do_step

    def plain_attributes(self, model):
        """``model.__dict__`` when every signal is a plain instance attribute, else None.

        The C layer then reads and writes the signals in the instance dict directly (the same
        objects ``getattr``/``setattr`` would reach: no class attribute of these names is a data
        descriptor), which is several times cheaper than the generic attribute protocol.
        """
        d = getattr(model, "__dict__", None)
        cls = type(model)
        if not isinstance(d, dict) or any(hasattr(type(getattr(cls, row[0], None)), "__set__") for row in self.table):
            return None
        return d

    @staticmethod
    def save(model) -> bytes:
        """The whole component as bytes (fmi2GetFMUstate, fmi2SerializeFMUstate).

        A component whose state pickling leaves out carries it in its own pickling (the plant's
        pymunk space: :mod:`plant.pymunk_state`), so a restore continues bit for bit.
        """
        return pickle.dumps(model, protocol=pickle.HIGHEST_PROTOCOL)

    @staticmethod
    def load(blob: bytes):
        """A component from :meth:`save`'s bytes (fmi2SetFMUstate)."""
        return pickle.loads(blob)
