"""FMU face of the target environment (src/environment)."""
from pythonfmu import Fmi2Slave

import hmi_fmu_face
from environment.environment import TargetEnvironment


class HmiTarget(Fmi2Slave):
    """Target environment: Motion Compression mapping and virtual walls rendered as contact forces."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        hmi_fmu_face.attach(self, TargetEnvironment, self.__doc__, step_size=1e-3, stop_time=40.0)

    def exit_initialization_mode(self):
        hmi_fmu_face.exit_initialization_mode(self)

    def do_step(self, current_time, step_size):
        return hmi_fmu_face.do_step(self, current_time, step_size)
