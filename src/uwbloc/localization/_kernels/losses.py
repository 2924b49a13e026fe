"""Robust losses and the range-bias unknown for the Newton kernel (batched, ``(N, B)`` layout).

The robust cost follows :func:`scipy.optimize.least_squares`: with residuals ``e_i = d_i - r_i``
(plus the bias ``b`` when estimated), weights ``w_i`` and soft thresholds ``c_i``,

    L(p) = sum_i w_i c_i**2 rho(z_i),   z_i = e_i**2 / c_i**2,

``rho(z) = z`` for ``"linear"`` (Eq. 2), ``2 sqrt(1 + z) - 2`` for ``"soft_l1"``, ``z`` / ``2
sqrt(z) - 1`` below / above 1 for ``"huber"``, ``log(1 + z)`` for ``"cauchy"``. Its gradient is
``sum omega_i e_i u_i`` with ``omega_i = w_i rho'(z_i)`` (the IRLS weights) and its Hessian

    H = sum w_i (rho' + 2 z rho'') u_i u_i^T + sum omega_i (e_i / d_i) (I - u_i u_i^T),

used by the damped Newton step where it is positive definite; elsewhere the always-PSD IRLS
matrix ``sum omega_i u_i u_i^T`` is (:mod:`.newton`).

With ``bias`` the range model is ``r_i = |p - a_i| + b``: ``b`` is profiled out (for each ``p``
the ``b`` minimising ``L``: the weighted mean of ``r - d`` for the linear loss, a few IRLS
steps from it otherwise), and the 2-D step uses the Schur complement ``H - s s^T / S`` with
``s = sum omega u``, ``S = sum omega`` (exact for the linear loss, the IRLS approximation for
robust ones).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from uwbloc._validation import FloatArray
from uwbloc.localization._kernels.newton import (
    _COST,
    _GX,
    _GXX,
    _GXY,
    _GY,
    _GYY,
    _HXX,
    _HXY,
    _HYY,
    _STATE_ROWS,
    _X,
    _Y,
    rowsum,
    unit_offsets,
)

LOSSES = ("linear", "huber", "soft_l1", "cauchy")
#: Default soft threshold ``f_scale`` of a robust loss, in range standard deviations: a range
#: is down-weighted once its residual exceeds about this many sigma.
DEFAULT_F_SCALE_SIGMAS = 2.0
# IRLS steps of the profiled bias for a robust loss (the location problem converges quickly).
BIAS_IRLS_STEPS = 4


def rho(loss: str, z: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``rho(z)``, ``rho'(z)`` and ``rho''(z)`` of scipy's losses (``z = e**2 / c**2 >= 0``)."""
    if loss == "linear":
        one = np.ones_like(z)
        return z, one, np.zeros_like(z)
    if loss == "soft_l1":
        t = 1.0 + z
        s = np.sqrt(t)
        return 2.0 * (s - 1.0), 1.0 / s, -0.5 / (t * s)
    if loss == "huber":
        small = z <= 1.0
        big = np.where(small, 1.0, z)
        s = np.sqrt(big)
        return (
            np.where(small, z, 2.0 * s - 1.0),
            np.where(small, 1.0, 1.0 / s),
            np.where(small, 0.0, -0.5 / (big * s)),
        )
    if loss == "cauchy":
        t = 1.0 + z
        return np.log1p(z), 1.0 / t, -1.0 / (t * t)
    raise ValueError(f"unknown loss {loss!r}")


@dataclass
class Model:
    """Loss, squared thresholds ``c2`` (N, m) in the scaled frame, and the bias unknown."""

    loss: str
    c2: FloatArray | None
    bias: bool

    def take(self, keep: np.ndarray) -> Model:
        """The model of the problems (columns) ``keep``."""
        return Model(self.loss, None if self.c2 is None else self.c2[:, keep], self.bias)

    def _weights(self, w: FloatArray | None, e: FloatArray) -> tuple[FloatArray, ...]:
        """``rho * w * c2`` (the cost terms), ``omega`` and ``omega2`` for residuals ``e``."""
        weight = np.ones_like(e) if w is None else w
        if self.loss == "linear" or self.c2 is None:
            return weight * e * e, weight, weight
        z = e * e / self.c2
        value, first, second = rho(self.loss, z)
        omega = weight * first
        return weight * self.c2 * value, omega, weight * (first + 2.0 * z * second)

    def information_weights(self, w: FloatArray | None, e: FloatArray) -> FloatArray:
        """``omega = w rho'(z)``: each range's weight in the fit's (IRLS) Fisher information."""
        return self._weights(w, e)[1]

    def bias_at(self, d: FloatArray, r: FloatArray, w: FloatArray | None) -> FloatArray:
        """The profiled bias for distances ``d`` (N, m): ``argmin_b L``."""
        weight = np.ones_like(d) if w is None else w
        gap = r - d
        total = rowsum(weight)
        b = rowsum(weight * gap) / total
        if self.loss != "linear" and self.c2 is not None:
            for _ in range(BIAS_IRLS_STEPS):
                _, omega, _ = self._weights(w, d + b - r)
                norm = rowsum(omega)
                b = np.where(norm > 0, rowsum(omega * gap) / np.where(norm > 0, norm, 1.0), b)
        return b

    def residuals(
        self, ax: FloatArray, ay: FloatArray, r: FloatArray, w: FloatArray | None, x: Any, y: Any
    ) -> tuple[FloatArray, FloatArray]:
        """Residuals ``e`` (N, m) at (x, y), with the profiled bias (0 without), and ``b``."""
        d = np.sqrt((x - ax) ** 2 + (y - ay) ** 2)
        b = self.bias_at(d, r, w) if self.bias else np.zeros(d.shape[1])
        return d + b - r, b

    def cost(
        self, ax: FloatArray, ay: FloatArray, r: FloatArray, w: FloatArray | None, x: Any, y: Any
    ) -> FloatArray:
        """The robust (profiled) cost at (x, y), shape (m,)."""
        e, _ = self.residuals(ax, ay, r, w, x, y)
        terms, _, _ = self._weights(w, e)
        return rowsum(terms)

    def evaluate(
        self, ax: FloatArray, ay: FloatArray, r: FloatArray, w: FloatArray | None, x: Any, y: Any
    ) -> FloatArray:
        """The state of :func:`.newton.refine` (cost, gradient, Hessian, IRLS matrix), (11, m)."""
        out = np.empty((_STATE_ROWS, x.shape[0]))
        out[_X] = x
        out[_Y] = y
        d, inv, ux, uy = unit_offsets(ax, ay, x, y)
        e = d - r
        if self.bias:
            e = e + self.bias_at(d, r, w)
        terms, omega, omega2 = self._weights(w, e)
        out[_COST] = rowsum(terms)
        oe = omega * e
        out[_GX] = rowsum(oe * ux)
        out[_GY] = rowsum(oe * uy)
        oux, ouy = omega * ux, omega * uy
        gxx, gxy, gyy = rowsum(oux * ux), rowsum(oux * uy), rowsum(ouy * uy)
        # Curvature of the circles, sum omega q (I - u u^T) with q = e / d.
        oq = oe * inv
        cxx, cxy, cyy = rowsum(oq * uy * uy), -rowsum(oq * ux * uy), rowsum(oq * ux * ux)
        o2ux, o2uy = omega2 * ux, omega2 * uy
        hxx, hxy, hyy = rowsum(o2ux * ux) + cxx, rowsum(o2ux * uy) + cxy, rowsum(o2uy * uy) + cyy
        if self.bias:
            # Schur complement of the bias: the curvature left once b follows p.
            total = rowsum(omega)
            safe = np.where(total > 0, total, 1.0)
            sx, sy = rowsum(oux), rowsum(ouy)
            kxx, kxy, kyy = sx * sx / safe, sx * sy / safe, sy * sy / safe
            gxx, gxy, gyy = gxx - kxx, gxy - kxy, gyy - kyy
            hxx, hxy, hyy = hxx - kxx, hxy - kxy, hyy - kyy
        out[_GXX], out[_GXY], out[_GYY] = gxx, gxy, gyy
        out[_HXX], out[_HXY], out[_HYY] = hxx, hxy, hyy
        return out
