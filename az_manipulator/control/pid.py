"""A PID for one signal (scalar or vector), stepped once per policy step."""
from __future__ import annotations

import numpy as np

POLICY_DT_S = 0.05  # the policy acts at 20 Hz; the 2021 code assumed 0.01 s and mis-scaled ki, kd


class PID:
    """``u = kp e + ki integral(e) + kd de/dt``, clipped to ``output_limits``.

    Anti-windup: the integral grows only while the output is unsaturated or the error drives
    it back out of saturation, and ``ki * integral`` is clamped to the output range, so a long
    saturated stretch cannot store more than one full-range output's worth.
    Each instance keeps its own state: use one per signal, never share one between signals.
    """

    def __init__(self, kp, ki=0.0, kd=0.0, dt: float = POLICY_DT_S, output_limits=(-np.inf, np.inf),
                 size: int | None = None):
        if dt <= 0:
            raise ValueError(f"dt must be positive, got {dt}")
        shape = () if size is None else (size,)
        self.kp, self.ki, self.kd = (np.broadcast_to(np.asarray(g, float), shape).copy() for g in (kp, ki, kd))
        lo, hi = output_limits
        self.lower = np.broadcast_to(np.asarray(lo, float), shape).copy()
        self.upper = np.broadcast_to(np.asarray(hi, float), shape).copy()
        if np.any(self.lower > self.upper):
            raise ValueError("output_limits: lower bound above upper bound")
        self.dt = float(dt)
        self.shape = shape
        self.reset()

    def reset(self) -> None:
        self.integral = np.zeros(self.shape)
        self.prev_error: np.ndarray | None = None

    def step(self, error) -> np.ndarray:
        """Advance one ``dt`` with the current error (target - measured); returns the clipped output."""
        e = np.broadcast_to(np.asarray(error, float), self.shape)
        derivative = np.zeros(self.shape) if self.prev_error is None else (e - self.prev_error) / self.dt
        self.prev_error = e.copy()

        candidate = self.integral + e * self.dt
        unclipped = self.kp * e + self.ki * candidate + self.kd * derivative
        pushing_out = ((unclipped > self.upper) & (e > 0)) | ((unclipped < self.lower) & (e < 0))
        self.integral = np.where(pushing_out, self.integral, candidate)
        self._clamp_integral()

        u = self.kp * e + self.ki * self.integral + self.kd * derivative
        return np.clip(u, self.lower, self.upper)

    def _clamp_integral(self) -> None:
        with np.errstate(divide="ignore", invalid="ignore"):
            bound = np.where(self.ki > 0, np.maximum(np.abs(self.lower), np.abs(self.upper)) / self.ki, np.inf)
        self.integral = np.clip(self.integral, -bound, bound)
