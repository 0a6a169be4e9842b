"""FMU face of the admittance controller (src/controller/admittance.py)."""
from pythonfmu import Fmi2Slave

import hmi_fmu_face
from controller.admittance import AdmittanceController


class HmiAdmittance(Fmi2Slave):
    """Admittance controller (eq. 1) with a Cartesian position loop for the haptic manipulator."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        hmi_fmu_face.attach(self, AdmittanceController, self.__doc__, step_size=1e-3, stop_time=40.0)

    def exit_initialization_mode(self):
        hmi_fmu_face.exit_initialization_mode(self)

    def do_step(self, current_time, step_size):
        return hmi_fmu_face.do_step(self, current_time, step_size)
