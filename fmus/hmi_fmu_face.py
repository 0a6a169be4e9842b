"""Thin FMI 2.0 face (pythonfmu) over a plain-Python component.

Bundled unchanged into every FMU of this project.  An FMU script defines a
class that derives *directly* from ``Fmi2Slave`` (pythonfmu 0.7.0 finds the
model class of a second instance in the same process only then) and calls the
three functions below:

* :func:`attach` registers one FMI variable per :class:`interface.Signal` of
  the component's table; until initialisation the values live on a staging
  namespace that holds the start values;
* :func:`exit_initialization_mode` builds the component from the parameters
  (it validates them) and hands it the inputs set so far;
* :func:`do_step` forwards the step.

Bad input never corrupts the state.  pythonfmu 0.7.0 maps a ``do_step`` that
returns False to fmi2Discard and a raised exception to fmi2Fatal; it has no
path to fmi2Error.  Hence: a NaN/inf input logs an error-level message naming
the variable and value and the step is refused (fmi2Discard, state untouched,
the master may correct the input and retry); an invalid parameter logs the
same kind of message and initialisation is refused (fmi2Fatal).
"""
from __future__ import annotations

import operator
import types

from pythonfmu import Fmi2Causality, Fmi2Variability
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Status
from pythonfmu.variables import Boolean, Integer, Real, String

from interface import ComponentError

_TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}


def attach(slave, component, description: str, step_size: float, stop_time: float) -> None:
    """Register the component's signals as the slave's FMI variables.

    Parameters
    ----------
    slave : pythonfmu.Fmi2Slave
        The FMU instance being constructed.
    component : type
        A subclass of :class:`interface.Component`.
    description : str
        The FMU's description (modelDescription ``description``).
    step_size, stop_time : float
        The DefaultExperiment, s.
    """
    slave._component = component
    slave.description = description
    slave.default_experiment = DefaultExperiment(start_time=0.0, stop_time=stop_time, step_size=step_size)
    slave._m = types.SimpleNamespace(**{s.name: s.start for s in component.SIGNALS})
    for s in component.SIGNALS:
        slave.register_variable(_variable(slave, s))
    _install_fast_access(slave, component)


def _install_fast_access(slave, component) -> None:
    """Replace pythonfmu's per-variable getter/setter loops by one attrgetter per request.

    pythonfmu's ``get_real`` calls a Python getter per variable and checks its
    type; a master asks for the same value references every step, so the
    attribute names are resolved once per distinct request and read in one
    ``operator.attrgetter`` call.  Values and types are those of the
    staging namespace or the component; the C++ side converts them exactly as it
    converts the generic path's results.
    """
    names = [s.name for s in component.SIGNALS]
    types_ = [s.type for s in component.SIGNALS]
    getters, setters = {}, {}

    def names_of(vrs, want):
        for vr in vrs:
            if types_[vr] != want:
                raise TypeError(f"Variable with valueReference={vr} is not of type {want}!")
        return [names[vr] for vr in vrs]

    def lookup(vrs, want):
        key = (want, tuple(vrs))
        g = getters.get(key)
        if g is None:
            g = operator.attrgetter(*names_of(vrs, want)) if vrs else (lambda m: ())
            if len(vrs) == 1:
                g1 = g
                g = lambda m: (g1(m),)  # noqa: E731 (a getter like attrgetter's)
            getters[key] = g
        return g

    def make_get(want):
        # pythonfmu's C++ side converts each item with PyFloat_AsDouble / PyLong_AsLong /
        # PyObject_IsTrue, so the attribute values are returned as they are.
        def get(vrs):
            return list(lookup(vrs, want)(slave._m))
        return get

    def make_set(want):
        def set_(vrs, values):
            key = (want, tuple(vrs))
            ns = setters.get(key)
            if ns is None:
                ns = setters[key] = names_of(vrs, want)
            m = slave._m
            for n, v in zip(ns, values):
                setattr(m, n, v)
        return set_

    slave.get_real = make_get("Real")
    slave.get_integer = make_get("Integer")
    slave.get_boolean = make_get("Boolean")
    slave.set_real = make_set("Real")
    slave.set_integer = make_set("Integer")
    slave.set_boolean = make_set("Boolean")


def _variable(slave, s):
    name = s.name

    def getter():
        return getattr(slave._m, name)

    def setter(value):
        setattr(slave._m, name, value)

    return _TYPES[s.type](name, causality=getattr(Fmi2Causality, s.causality),
                          description=s.description,
                          variability=getattr(Fmi2Variability, s.variability),
                          getter=getter, setter=setter)


def _log_error(slave, err: Exception) -> None:
    slave.log(f"{type(slave).__name__} '{slave.instance_name}': {err}", Fmi2Status.error)


def exit_initialization_mode(slave) -> None:
    """Build the component from the staged parameters; refuse invalid ones."""
    staged = slave._m
    signals = slave._component.SIGNALS
    params = {s.name: getattr(staged, s.name) for s in signals if s.causality == "parameter"}
    try:
        model = slave._component(**params)
    except ComponentError as err:
        _log_error(slave, err)
        raise
    for s in signals:
        if s.causality == "input":
            setattr(model, s.name, getattr(staged, s.name))
    slave._m = model


def on_grid(value: float, h: float) -> float:
    """``value`` snapped to the nearest multiple of ``h`` when it is within 1e-6 h of it.

    Masters represent time differently: libcosim counts integer nanoseconds,
    Ecos accumulates ``t += h``, ours computes ``t0 + k h``.  The components use
    ``t`` and ``dt`` (speed profile, tracker sample times, hand wander), so a
    last-bit difference in the clock would grow, through the loop's quantisers
    and saturations, into visibly different runs.  Snapping makes every master
    that steps on the grid drive the components with the same doubles; times
    that are not near the grid pass unchanged.
    """
    n = round(value / h)
    return n * h if abs(value - n * h) <= 1e-6 * h else value


def do_step(slave, current_time: float, step_size: float) -> bool:
    """Advance the component; False (fmi2Discard, logged as error) on bad input."""
    h = on_grid(step_size, slave.default_experiment.step_size)
    try:
        slave._m.do_step(on_grid(current_time, h), h)
    except ComponentError as err:
        _log_error(slave, err)
        return False
    return True
