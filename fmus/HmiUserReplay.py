"""FMU face of the replayed user (src/user_model/replay.py): a vendor's drop-in for HmiUser."""
from pythonfmu import Fmi2Slave

import hmi_fmu_face

try:
    from user_model.replay import ReplayUser
except ImportError:
    # pythonfmu runs every FMU of a process in one interpreter: when HmiUser was loaded first, the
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


class HmiUserReplay(Fmi2Slave):
    """Replayed user: head and hand goal from a recorded walk (CSV in the resources), arm impedance on the handle."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        hmi_fmu_face.attach(self, ReplayUser, self.__doc__, step_size=1e-3, stop_time=40.0)

    def exit_initialization_mode(self):
        # A relative walk_csv names a file in this FMU's resources folder.
        self._component = ReplayUser.resolving_in(self.resources)
        hmi_fmu_face.exit_initialization_mode(self)

    def do_step(self, current_time, step_size):
        return hmi_fmu_face.do_step(self, current_time, step_size)
