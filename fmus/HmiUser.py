"""FMU face of the walking-user model (src/user_model)."""
from user_model.user import UserModel as COMPONENT  # noqa: F401

#: modelDescription.xml ``description``
DESCRIPTION = "Walking user: path, speed profile, hand on the handle with arm impedance, head tracker with noise."
#: DefaultExperiment: the step size the components are tuned for, s, and the stop time, s
STEP_SIZE = 1e-3
STOP_TIME = 40.0
