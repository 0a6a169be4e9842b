"""FMU face of the plant: PPU gantry and parallel SCARA in pymunk (src/plant)."""
from plant.plant import Plant as COMPONENT  # noqa: F401

#: modelDescription.xml ``description``
DESCRIPTION = "Semi-mobile haptic interface hardware: Cartesian PPU + parallel planar SCARA (pymunk)."
#: DefaultExperiment: the step size the components are tuned for, s, and the stop time, s
STEP_SIZE = 1e-3
STOP_TIME = 40.0
