"""FMU face of the admittance controller (src/controller/admittance.py)."""
from controller.admittance import AdmittanceController as COMPONENT  # noqa: F401

#: modelDescription.xml ``description``
DESCRIPTION = "Admittance controller (eq. 1) with a Cartesian position loop for the haptic manipulator."
#: DefaultExperiment: the step size the components are tuned for, s, and the stop time, s
STEP_SIZE = 1e-3
STOP_TIME = 40.0
