"""Errors the co-simulation tools report to the user as one readable line."""


class CosimError(Exception):
    """A problem with the user's input (an .ssp, a parameter, an option); exit code 2."""

    exit_code = 2


class SSPError(CosimError):
    """A malformed, incomplete or unsafe .ssp archive."""


class SimulationError(CosimError):
    """An FMU refused a call during a run (exit code 3); the partial results are kept."""

    exit_code = 3
