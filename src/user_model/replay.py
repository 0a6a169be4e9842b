"""A second user model with the interface of :class:`user_model.user.UserModel`: a recorded walk, replayed.

This is the "vendor swap" of the closed loop: any FMU with the same inputs
and outputs (names, types, units; ``docs/vendor-contract.md``) can take the
place of ``UserModel``.  :class:`ReplayUser` reads the head and hand-goal
trajectories from a CSV file instead of generating them, and pushes the
handle through the same arm impedance as the real model.  The recorded head
is both the true head (``x_head``) and the tracked head (``x_head_meas``,
always valid): the replay has no tracker model.

The CSV has a header row and one row per sample, times strictly increasing:

========================  ========  ================================================
column                    unit      needed
========================  ========  ================================================
``time``                  s         yes
``x_head_x/y``            m         yes
``x_hand_goal_x/y``       m         yes
``v_hand_goal_x/y``       m/s       no (default: slope of the hand goal between samples)
``s_walked``              m         no (default: arc length of the head polyline)
``psi``                   rad       no (default: heading of the head motion, unwrapped)
``psi_dot``               rad/s     no (default: slope of ``psi``)
``v_walk_now``            m/s       no (default: slope of ``s_walked``)
``walking_done``          0/1       no (default: 1 from the last sample on)
========================  ========  ================================================

A header may carry units as in our result files (``x_head_x [m]``).  Between
samples every column is interpolated linearly (Booleans are held); before the
first and after the last sample the end values are held.  A time within
``1e-9`` s of a sample takes that sample exactly, so a walk recorded on the
co-simulation grid replays bit for bit.
"""
from __future__ import annotations

import bisect
import csv
import math
import os
import stat
from typing import Dict, List, Optional

from interface import Component, ParameterError
from interface.signals import P, by_causality, flatten

from . import signals as _user
from .hand import arm_force

_BY_NAME = {s.name: s for s in _user.SIGNALS}

#: Columns the walk CSV must have.
REQUIRED = ("time", "x_head_x", "x_head_y", "x_hand_goal_x", "x_hand_goal_y")
#: Columns replayed when present (derived otherwise).
OPTIONAL = ("v_hand_goal_x", "v_hand_goal_y", "s_walked", "psi", "psi_dot", "v_walk_now", "walking_done")

SIGNALS = flatten(
    P("walk_csv", "String", "", "walk.csv",
      "The recorded walk: a CSV file with columns time, x_head_x, x_head_y, x_hand_goal_x, "
      "x_hand_goal_y (and optionally v_hand_goal_x/y, s_walked, psi, psi_dot, v_walk_now, "
      "walking_done); a relative path is resolved in the FMU's resources folder."),
    _BY_NAME["K_arm"], _BY_NAME["D_arm"], _BY_NAME["F_U_max"], _BY_NAME["held_back_dist"],
    by_causality(_user.SIGNALS, "input"),
    by_causality(_user.SIGNALS, "output"),
)


#: Largest walk file read, bytes (a 1-hour walk at 10 ms is about 30 MB).
MAX_WALK_BYTES = 64 * 1024 ** 2
#: Environment variable: folders (``os.pathsep``-separated) an FMU may read a walk from besides its resources.
WALK_DIRS_ENV = "HMI_WALK_DIRS"


def _read_bounded(path: str) -> str:
    """The text of a regular file of at most :data:`MAX_WALK_BYTES` (no device, FIFO or socket).

    The file is opened without blocking (a FIFO with no writer would block
    ``open``) and checked with ``fstat`` on the open descriptor, so a file
    swapped for a device between the check and the read is still refused.
    """
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as err:
        raise ParameterError("walk_csv", path, f"cannot be read: {err.strerror or err}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise ParameterError("walk_csv", path, "is not a regular file (a device, FIFO or folder); refused")
        if st.st_size > MAX_WALK_BYTES:
            raise ParameterError("walk_csv", path, f"is {st.st_size} bytes, more than the {MAX_WALK_BYTES} allowed")
        with os.fdopen(fd, "rb", closefd=False) as f:
            data = f.read(MAX_WALK_BYTES + 1)
    except OSError as err:
        raise ParameterError("walk_csv", path, f"cannot be read: {err.strerror or err}") from None
    finally:
        os.close(fd)
    if len(data) > MAX_WALK_BYTES:
        raise ParameterError("walk_csv", path, f"is more than the {MAX_WALK_BYTES} bytes allowed")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise ParameterError("walk_csv", path, "is not UTF-8 text") from None


def read_walk(path: str) -> Dict[str, List[float]]:
    """Read and check a walk CSV.

    Parameters
    ----------
    path : str
        The file.

    Returns
    -------
    dict
        Column name (units stripped) -> list of floats, every column of
        :data:`REQUIRED` and :data:`OPTIONAL` (derived ones filled in).

    Raises
    ------
    ParameterError
        (on ``walk_csv``) when the file is missing, lacks a required column,
        has a non-numeric or non-finite value, fewer than one row, or times
        that do not increase strictly.
    """
    rows = list(csv.reader(_read_bounded(path).splitlines()))
    if not rows:
        raise ParameterError("walk_csv", path, "is empty")
    header = [h.split(" [")[0].strip() for h in rows[0]]
    missing = [c for c in REQUIRED if c not in header]
    if missing:
        raise ParameterError("walk_csv", path, f"lacks the column(s) {', '.join(missing)}")
    body = [r for r in rows[1:] if r]
    if not body:
        raise ParameterError("walk_csv", path, "has no sample")
    cols: Dict[str, List[float]] = {}
    for name in REQUIRED + OPTIONAL:
        if name not in header:
            continue
        j = header.index(name)
        try:
            vals = [float(r[j]) for r in body]
        except (ValueError, IndexError):
            raise ParameterError("walk_csv", path, f"column {name} has a missing or non-numeric value") from None
        if not all(math.isfinite(v) for v in vals):
            raise ParameterError("walk_csv", path, f"column {name} has a non-finite value")
        cols[name] = vals
    t = cols["time"]
    if any(b <= a for a, b in zip(t, t[1:])):
        raise ParameterError("walk_csv", path, "times must increase strictly")
    _derive(cols)
    return cols


def _slope(t: List[float], y: List[float]) -> List[float]:
    """Backward differences (forward at the first sample; 0 for a single sample)."""
    if len(t) < 2:
        return [0.0] * len(t)
    d = [(y[i] - y[i - 1]) / (t[i] - t[i - 1]) for i in range(1, len(t))]
    return [d[0]] + d


def _derive(cols: Dict[str, List[float]]) -> None:
    t = cols["time"]
    hx, hy = cols["x_head_x"], cols["x_head_y"]
    for c in "xy":
        cols.setdefault(f"v_hand_goal_{c}", _slope(t, cols[f"x_hand_goal_{c}"]))
    if "s_walked" not in cols:
        s = [0.0]
        for i in range(1, len(t)):
            s.append(s[-1] + math.hypot(hx[i] - hx[i - 1], hy[i] - hy[i - 1]))
        cols["s_walked"] = s
    if "psi" not in cols:
        psi, last = [], 0.0
        for i in range(len(t)):
            j0, j1 = (i - 1, i) if i > 0 else (0, min(1, len(t) - 1))
            dx, dy = hx[j1] - hx[j0], hy[j1] - hy[j0]
            if math.hypot(dx, dy) > 1e-12:
                a = math.atan2(dy, dx)
                last = a + 2 * math.pi * round((last - a) / (2 * math.pi))
            psi.append(last)
        cols["psi"] = psi
    cols.setdefault("psi_dot", _slope(t, cols["psi"]))
    cols.setdefault("v_walk_now", [max(0.0, v) for v in _slope(t, cols["s_walked"])])
    cols.setdefault("walking_done", [0.0] * (len(t) - 1) + [1.0])


class ReplayUser(Component):
    """Replayed user: head and hand goal from a recorded walk, the hand on the handle through an arm impedance.

    Parameters
    ----------
    **params
        ``walk_csv``, ``K_arm``, ``D_arm``, ``F_U_max``, ``held_back_dist``.

    Notes
    -----
    Per step ``t -> t + dt`` the recorded head and hand goal at ``t + dt``
    become the outputs and ``F_U = K_arm (x_hand_goal - x_E) + D_arm
    (v_hand_goal - v_E)`` with the handle state held as input during the
    step (no direct feed-through), saturated at ``F_U_max`` - the same law
    as :class:`user_model.user.UserModel`.  At ``t = 0`` the hand holds the
    handle at the hand goal, at rest.
    """

    SIGNALS = SIGNALS
    #: Folder a relative ``walk_csv`` is resolved in (the FMU's resources; see :meth:`resolving_in`).
    base_dir: Optional[str] = None

    @classmethod
    def resolving_in(cls, folder: Optional[str]):
        """A subclass that resolves a relative ``walk_csv`` in ``folder`` (one per FMU instance)."""
        return type(cls.__name__, (cls,), {"base_dir": folder, "__doc__": cls.__doc__})

    def walk_path(self) -> str:
        """The walk CSV's path (``walk_csv`` resolved in :attr:`base_dir` if relative).

        Inside an FMU (:attr:`base_dir` set) the file must lie, once symbolic
        links are resolved, in the resources folder or in a folder named by
        the environment variable :data:`WALK_DIRS_ENV`; anything else is
        refused, so a parameter cannot make the FMU read arbitrary files.
        """
        p = os.path.expanduser(self.walk_csv)
        if not os.path.isabs(p) and self.base_dir:
            p = os.path.join(self.base_dir, p)
        if self.base_dir:
            real = os.path.realpath(p)
            allowed = [self.base_dir] + [d for d in os.environ.get(WALK_DIRS_ENV, "").split(os.pathsep) if d]
            if not any(os.path.commonpath([real, os.path.realpath(d)]) == os.path.realpath(d) for d in allowed):
                raise ParameterError("walk_csv", self.walk_csv, "lies outside the FMU's resources folder and the "
                                     f"folders of {WALK_DIRS_ENV}; refused")
        return p

    def validate(self) -> None:
        """Read the walk (the checks of :func:`read_walk`)."""
        if not self.walk_csv.strip():
            raise ParameterError("walk_csv", self.walk_csv, "must name a CSV file")
        self._walk = read_walk(self.walk_path())

    def initialize(self) -> None:
        """Set the t = 0 outputs from the walk's start."""
        self._set_walk(0.0)
        self.e_hand = 0.0
        self.held_back = False
        self.F_U_x, self.F_U_y = arm_force(
            self.x_hand_goal_x, self.x_hand_goal_y, self.v_hand_goal_x, self.v_hand_goal_y,
            self.x_hand_goal_x, self.x_hand_goal_y, 0.0, 0.0, self.K_arm, self.D_arm, self.F_U_max)

    def _set_walk(self, t: float) -> None:
        w = self._walk
        times = w["time"]
        i = bisect.bisect_left(times, t)
        exact = None
        for j in (i - 1, i):
            if 0 <= j < len(times) and abs(times[j] - t) <= 1e-9:
                exact = j
        if exact is not None:
            def at(name):
                return w[name][exact]
            done = w["walking_done"][exact] > 0.5
        elif i == 0 or i == len(times):
            k = 0 if i == 0 else len(times) - 1

            def at(name):
                return w[name][k]
            done = w["walking_done"][k] > 0.5 or i == len(times)
        else:
            a = (t - times[i - 1]) / (times[i] - times[i - 1])

            def at(name):
                y0, y1 = w[name][i - 1], w[name][i]
                return y0 + a * (y1 - y0)
            done = w["walking_done"][i - 1] > 0.5
        self.x_head_x, self.x_head_y = at("x_head_x"), at("x_head_y")
        self.x_head_meas_x, self.x_head_meas_y = self.x_head_x, self.x_head_y
        self.head_valid = True
        self.x_hand_goal_x, self.x_hand_goal_y = at("x_hand_goal_x"), at("x_hand_goal_y")
        self.v_hand_goal_x, self.v_hand_goal_y = at("v_hand_goal_x"), at("v_hand_goal_y")
        self.s_walked, self.psi, self.psi_dot = at("s_walked"), at("psi"), at("psi_dot")
        self.v_walk_now = at("v_walk_now")
        self.walking_done = bool(done)

    def step(self, t: float, dt: float) -> None:
        """Replay the walk at ``t + dt``; the arm force from the handle state held as input."""
        ex, ey = self.x_E_x, self.x_E_y
        self._set_walk(t + dt)
        gx, gy = self.x_hand_goal_x, self.x_hand_goal_y
        self.F_U_x, self.F_U_y = arm_force(gx, gy, self.v_hand_goal_x, self.v_hand_goal_y,
                                           ex, ey, self.v_E_x, self.v_E_y,
                                           self.K_arm, self.D_arm, self.F_U_max)
        e = math.hypot(gx - ex, gy - ey)
        self.e_hand = e
        self.held_back = e > self.held_back_dist

    @property
    def duration(self) -> float:
        """Time of the walk's last sample, s."""
        return self._walk["time"][-1]
