"""First-order low-pass filter, smoothing the velocity commands between policy steps."""
from __future__ import annotations

import math

import numpy as np


class LowPassFilter:
    """``y += alpha (x - y)`` with ``alpha = dt / (RC + dt)``, ``RC = 1 / (2 pi fc)``, ``dt = 1 / fs``.

    The state starts at ``initial`` (default 0: the robot starts at rest), elementwise for vectors.
    """

    def __init__(self, fs: float = 100.0, fc: float = 40.0, initial=0.0):
        if fs <= 0 or fc <= 0:
            raise ValueError(f"fs and fc must be positive, got fs={fs}, fc={fc}")
        rc = 1.0 / (2.0 * math.pi * fc)
        dt = 1.0 / fs
        self.alpha = dt / (rc + dt)
        self.initial = initial
        self.reset()

    def reset(self, value=None) -> None:
        self.y = np.array(self.initial if value is None else value, dtype=float)

    def step(self, x) -> np.ndarray:
        x = np.asarray(x, float)
        self.y = self.y + self.alpha * (x - self.y)
        return self.y.copy()
