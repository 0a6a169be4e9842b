"""Head tracker as a real one behaves: noise, outliers, occlusion dropouts, sampling.

Sec. I / III.D of the paper: the prepositioning must be robust "against noisy
measurements of the user position or outliers due, for example, to
occlusions in the tracking system".  This module produces such measurements.

Randomness comes from three independent generators spawned from one
``numpy.random.default_rng(seed)``:

* per-sample noise and outliers, drawn in blocks and indexed by the sample
  number ``k`` -- so the k-th sample's draw does not depend on the step size;
* dropouts, an alternating renewal process in continuous time (visible
  periods ~ Exp(rate), dropouts ~ Exp(mean duration)) -- also independent of
  the step size.  The long-run fraction of time in dropout is
  ``rate d / (1 + rate d)``;
* scheduled dropouts, deterministic intervals ``[start, start + duration)``
  (:func:`parse_schedule`), e.g. a 5 s tracker loss in the middle of a walk.
"""
from __future__ import annotations

import math

import numpy as np

_BLOCK = 4096
_EPS_T = 1e-9


def parse_schedule(text: str):
    """Parse a dropout schedule ``"start,duration;start,duration;..."`` (s) into intervals.

    Parameters
    ----------
    text : str
        Intervals separated by ``;``, start and duration by ``,``; blank = none.

    Returns
    -------
    tuple of (float, float)
        ``(start, end)`` per dropout, sorted by start.

    Raises
    ------
    interface.ParameterError
        Naming ``dropout_schedule`` for an entry that is not two finite numbers, a negative
        start or a non-positive duration.
    """
    from interface.errors import ParameterError

    out = []
    for i, e in enumerate((e.strip() for e in str(text or "").split(";")), start=1):
        if not e:
            continue
        parts = [p.strip() for p in e.split(",")]
        try:
            a, d = (float(p) for p in parts) if len(parts) == 2 else (None, None)
        except ValueError:
            a = d = None
        if a is None or not (math.isfinite(a) and math.isfinite(d)):
            raise ParameterError("dropout_schedule", text, f"entry {i} '{e}' is not 'start,duration' in s")
        if a < 0.0 or d <= 0.0:
            raise ParameterError("dropout_schedule", text,
                                 f"entry {i} '{e}': start must be >= 0 and duration > 0")
        out.append((a, a + d))
    return tuple(sorted(out))


class HeadTracker:
    """Sampled, noisy head measurement with a validity flag.

    Parameters
    ----------
    seed : int
        Seed of ``numpy.random.default_rng``.
    sigma : float
        Standard deviation of the Gaussian noise per coordinate, m.
    p_outlier : float
        Probability that a sample is an outlier, in [0, 1].
    outlier_size : float
        Distance of an outlier from the truth, m (uniform random direction).
    dropout_rate : float
        Rate at which dropouts start while visible, 1/s.
    dropout_duration : float
        Mean dropout duration, s.
    rate : float
        Sample rate, Hz; 0 = one sample per call of :meth:`update`.
    schedule : sequence of (float, float), optional
        Scheduled dropouts ``(start, end)``, s (:func:`parse_schedule`), on top of the random ones.

    Attributes
    ----------
    x, y : float
        Last measurement (held during dropouts), m.
    valid : bool
        False during a dropout.
    k : int
        Number of samples taken so far.
    """

    def __init__(self, seed, sigma, p_outlier, outlier_size, dropout_rate,
                 dropout_duration, rate, schedule=()):
        root = np.random.default_rng(seed)
        self._rng_noise, self._rng_drop = root.spawn(2)
        self.sigma, self.p_outlier, self.outlier_size = float(sigma), float(p_outlier), float(outlier_size)
        self.drop_rate, self.drop_dur = float(dropout_rate), float(dropout_duration)
        self.rate = float(rate)
        self.schedule = tuple(schedule)
        self.k = 0
        self._j = _BLOCK  # index in the current block
        self._nx = self._ny = self._u = self._ang = ()
        self.x = self.y = 0.0
        self.valid = True
        self.n_outliers = 0
        # dropout renewal process: current/next dropout interval [start, end)
        self._d_start = math.inf
        self._d_end = math.inf
        if self.drop_rate > 0.0 and self.drop_dur > 0.0:
            self._d_start = self._rng_drop.exponential(1.0 / self.drop_rate)
            self._d_end = self._d_start + self._rng_drop.exponential(self.drop_dur)

    def _refill(self):
        r = self._rng_noise
        n = r.standard_normal((2, _BLOCK))
        self._nx, self._ny = n[0].tolist(), n[1].tolist()
        self._u = r.random(_BLOCK).tolist()
        self._ang = (r.random(_BLOCK) * (2.0 * math.pi)).tolist()
        self._j = 0

    def in_dropout(self, t: float) -> bool:
        """Whether the tracker is occluded at time ``t`` (advance the renewal process).

        Parameters
        ----------
        t : float
            Time, s; calls must come with non-decreasing ``t``.
        """
        while t >= self._d_end:
            self._d_start = self._d_end + self._rng_drop.exponential(1.0 / self.drop_rate)
            self._d_end = self._d_start + self._rng_drop.exponential(self.drop_dur)
        return t >= self._d_start

    def _sample(self, t: float, x: float, y: float):
        if self._j >= _BLOCK:
            self._refill()
        j = self._j
        self._j = j + 1
        self.k += 1
        # in_dropout(t); the renewal process only advances once t reaches the dropout's end
        if (t >= self._d_start) if t < self._d_end else self.in_dropout(t):
            self.valid = False
            return
        if self.schedule and any(a <= t < b for a, b in self.schedule):
            self.valid = False
            return
        mx = x + self.sigma * self._nx[j]
        my = y + self.sigma * self._ny[j]
        if self._u[j] < self.p_outlier:
            a = self._ang[j]
            mx += self.outlier_size * math.cos(a)
            my += self.outlier_size * math.sin(a)
            self.n_outliers += 1
        self.x, self.y, self.valid = mx, my, True

    def start(self, x: float, y: float):
        """Take the first sample at ``t = 0`` of the true head ``(x, y)``.

        Parameters
        ----------
        x, y : float
            True head position at t = 0, m.

        Notes
        -----
        The dropout process starts visible, so the first sample is valid and
        seeds the held value.
        """
        self.x, self.y = x, y
        self._sample(0.0, x, y)

    def update(self, t: float, x: float, y: float):
        """Take the samples due up to time ``t`` of the true head ``(x, y)``.

        Parameters
        ----------
        t : float
            Time at the end of the step, s.
        x, y : float
            True head position at ``t``, m.

        Notes
        -----
        With ``rate > 0`` the samples are at ``k / rate``; every due sample
        consumes its draw (so the k-th draw is the same for any step size)
        and measures the head at the end of the step (latency < one step).
        """
        if self.rate <= 0.0:
            self._sample(t, x, y)
            return
        while self.k / self.rate <= t + _EPS_T:
            self._sample(self.k / self.rate, x, y)
