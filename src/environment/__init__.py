"""Target environment: Motion Compression mapping and virtual walls (Secs. I.A, III.A, IV.B)."""
from .environment import TargetEnvironment
from .motion_compression import CircleMap, IdentityMapping, MotionCompression, PathFrame, wrap_angle
from .signals import SIGNALS
from .walls import Wall, make_wall, parse_walls, wall_force

__all__ = ["TargetEnvironment", "SIGNALS", "CircleMap", "IdentityMapping", "MotionCompression",
           "PathFrame", "wrap_angle", "Wall", "make_wall", "parse_walls", "wall_force"]
