"""FMU face of the plant: PPU gantry and parallel SCARA in pymunk (src/plant)."""
from pythonfmu import Fmi2Slave

import hmi_fmu_face
from plant.plant import Plant


class HmiPlant(Fmi2Slave):
    """Semi-mobile haptic interface hardware: Cartesian PPU + parallel planar SCARA (pymunk)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        hmi_fmu_face.attach(self, Plant, self.__doc__, step_size=1e-3, stop_time=40.0)

    def exit_initialization_mode(self):
        hmi_fmu_face.exit_initialization_mode(self)

    def do_step(self, current_time, step_size):
        return hmi_fmu_face.do_step(self, current_time, step_size)
