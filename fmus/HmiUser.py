"""FMU face of the walking-user model (src/user_model)."""
from pythonfmu import Fmi2Slave

import hmi_fmu_face
from user_model.user import UserModel


class HmiUser(Fmi2Slave):
    """Walking user: path, speed profile, hand on the handle with arm impedance, head tracker with noise."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        hmi_fmu_face.attach(self, UserModel, self.__doc__, step_size=1e-3, stop_time=40.0)

    def exit_initialization_mode(self):
        hmi_fmu_face.exit_initialization_mode(self)

    def do_step(self, current_time, step_size):
        return hmi_fmu_face.do_step(self, current_time, step_size)
