"""FMU face of the PPU prepositioner (src/controller/prepositioner.py)."""
from pythonfmu import Fmi2Slave

import hmi_fmu_face
from controller.prepositioner import Prepositioner


class HmiPrepositioner(Fmi2Slave):
    """PPU prepositioner: reference at r_opt from the hand, tail on a virtual rope, head angle kappa (eqs. 2-9)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        hmi_fmu_face.attach(self, Prepositioner, self.__doc__, step_size=1e-3, stop_time=40.0)

    def exit_initialization_mode(self):
        hmi_fmu_face.exit_initialization_mode(self)

    def do_step(self, current_time, step_size):
        return hmi_fmu_face.do_step(self, current_time, step_size)
