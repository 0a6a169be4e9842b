"""FMU face of the replayed user (src/user_model/replay.py): a vendor's drop-in for HmiUser."""
try:
    from user_model.replay import ReplayUser
except ImportError:
    # The C layer runs every FMU of a process in one interpreter: when HmiUser was loaded first, the
    # ``user_model`` package in sys.modules is HmiUser's copy, which has no ``replay``.  Load ours.
    import importlib.util
    import os
    import sys

    _path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "user_model", "replay.py")
    _spec = importlib.util.spec_from_file_location("user_model.replay", _path)
    _module = importlib.util.module_from_spec(_spec)
    sys.modules["user_model.replay"] = _module
    _spec.loader.exec_module(_module)
    ReplayUser = _module.ReplayUser


#: modelDescription.xml ``description``
DESCRIPTION = ("Replayed user: head and hand goal from a recorded walk (CSV in the resources), arm"
               " impedance on the handle.")
#: DefaultExperiment: the step size the components are tuned for, s, and the stop time, s
STEP_SIZE = 1e-3
STOP_TIME = 40.0


def component(resources: str):
    """The component class of this FMU: a relative walk_csv names a file in the FMU's resources."""
    return ReplayUser.resolving_in(resources)
