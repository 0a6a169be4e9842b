"""The walking user (paper Secs. I.A, III.D, IV.B): path, speed profile, hand impedance, head tracker.

Public API: :class:`UserModel` (an ``interface.Component``; signals in
:data:`SIGNALS`) and :func:`initial_state` (start positions from parameters,
for the system's SSV files).
"""
from .hand import HandGoal, arm_force
from .paths import Path, Segment, circle_path, parse_waypoints, waypoint_path
from .scenarios import NOISY_TRACKING, SCENARIOS
from .signals import SIGNALS
from .speed_profile import SpeedProfile
from .tracker import HeadTracker
from .user import UserModel, build_path, initial_state

__all__ = ["UserModel", "initial_state", "SIGNALS", "SCENARIOS", "NOISY_TRACKING", "Path", "Segment",
           "circle_path", "waypoint_path", "parse_waypoints", "build_path", "SpeedProfile",
           "HandGoal", "arm_force", "HeadTracker"]
