"""The plant: PPU gantry + coaxial parallel SCARA in pymunk, sensors, user clearance (Secs. II, IV.A)."""
from . import kinematics
from .plant import Plant
from .signals import SIGNALS

__all__ = ["Plant", "SIGNALS", "kinematics"]
