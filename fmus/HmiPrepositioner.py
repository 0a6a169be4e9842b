"""FMU face of the PPU prepositioner (src/controller/prepositioner.py)."""
from controller.prepositioner import Prepositioner as COMPONENT  # noqa: F401

#: modelDescription.xml ``description``
DESCRIPTION = ("PPU prepositioner: reference at r_opt from the hand, tail on a virtual rope, head angle"
               " kappa (eqs. 2-9).")
#: DefaultExperiment: the step size the components are tuned for, s, and the stop time, s
STEP_SIZE = 1e-3
STOP_TIME = 40.0
