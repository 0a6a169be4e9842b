"""FMU face of the target environment (src/environment)."""
from environment.environment import TargetEnvironment as COMPONENT  # noqa: F401

#: modelDescription.xml ``description``
DESCRIPTION = "Target environment: Motion Compression mapping and virtual walls rendered as contact forces."
#: DefaultExperiment: the step size the components are tuned for, s, and the stop time, s
STEP_SIZE = 1e-3
STOP_TIME = 40.0
