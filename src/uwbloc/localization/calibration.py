"""Range-bias (antenna-delay) calibration from a recording at known distances.

UWB ranges carry a constant offset: the antenna delays of both radios, left uncalibrated, add
to every time of flight (FWF's field data read about 0.5 m short in flight). Record ranges at
surveyed distances, fit ``measured = true + b`` (``model="offset"``) or ``measured = (1 + k)
true + b`` (``model="affine"``, for a clock-frequency error as well), and subtract: either with
:meth:`RangeBiasCalibration.correct` before :func:`uwbloc.localize`, or by estimating ``b`` per
fix instead with ``localize(..., estimate_bias=True)`` when no calibration is at hand.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from uwbloc._validation import FloatArray, as_float_array, check_choice, check_finite

__all__ = ["RangeBiasCalibration", "calibrate_range_bias"]


@dataclass(frozen=True)
class RangeBiasCalibration:
    """A fitted range-error model ``measured = (1 + scale_error) * true + bias_m``.

    Attributes
    ----------
    bias_m, bias_std_m : float
        Additive offset and its standard error.
    scale_error, scale_error_std : float
        Relative scale error (0 and 0 for ``model="offset"``).
    residual_std_m : float
        RMS scatter of the recording about the fitted model (an estimate of the range noise).
    n_samples : int
    model : str
    """

    bias_m: float
    bias_std_m: float
    scale_error: float
    scale_error_std: float
    residual_std_m: float
    n_samples: int
    model: str

    def correct(self, ranges_m: ArrayLike) -> FloatArray:
        """Ranges with the fitted error removed: ``(measured - bias) / (1 + scale_error)``."""
        ranges = as_float_array(ranges_m, "ranges_m")
        return (ranges - self.bias_m) / (1.0 + self.scale_error)


def calibrate_range_bias(
    measured_m: ArrayLike,
    true_m: ArrayLike,
    *,
    sigma_m: ArrayLike | None = None,
    model: str = "offset",
) -> RangeBiasCalibration:
    """Fit the range bias from ranges ``measured_m`` taken at known distances ``true_m``.

    Parameters
    ----------
    measured_m, true_m : array_like, shape (n,)
        Measured ranges and the surveyed true distances (metres), at least 2 samples (3 for
        ``"affine"``).
    sigma_m : array_like, broadcastable to (n,), optional
        Per-sample range standard deviation: weighted least squares, and the standard errors
        follow from it. Without it the samples weigh equally and the standard errors come from
        the residual scatter.
    model : {"offset", "affine"}
        ``measured = true + b``, or ``measured = (1 + k) true + b``.

    Returns
    -------
    RangeBiasCalibration

    Examples
    --------
    >>> import numpy as np, uwbloc
    >>> true = np.array([2.0, 5.0, 10.0, 20.0])
    >>> cal = uwbloc.calibrate_range_bias(true + 0.45 + [0.01, -0.02, 0.0, 0.01], true)
    >>> round(cal.bias_m, 3)
    0.45
    """
    check_choice(model, "model", ("offset", "affine"))
    measured = as_float_array(measured_m, "measured_m")
    true = as_float_array(true_m, "true_m")
    if measured.ndim != 1 or true.shape != measured.shape:
        raise ValueError(
            f"`measured_m` {measured.shape} and `true_m` {true.shape} must be 1-D and alike"
        )
    check_finite(measured, "measured_m")
    check_finite(true, "true_m")
    if np.any(true < 0):
        raise ValueError(f"`true_m` must be >= 0; smallest value is {true.min():g}")
    params = 1 if model == "offset" else 2
    n = measured.size
    if n <= params:
        raise ValueError(f"model={model!r} needs at least {params + 1} samples, got {n}")
    # Solved in units of the largest distance, so that neither 1e-200 m nor 1e200 m distances
    # (or sigmas) under- or overflow when squared; lengths are scaled back at the end.
    unit = float(max(np.max(np.abs(measured)), np.max(true)))
    unit = unit if unit > 0 else 1.0
    measured, true = measured / unit, true / unit
    if sigma_m is None:
        weight = np.ones(n)
    else:
        given = as_float_array(sigma_m, "sigma_m")
        try:
            sigma = np.broadcast_to(given, measured.shape)
        except ValueError:
            raise ValueError(
                f"`sigma_m` with shape {given.shape} does not broadcast to {measured.shape}"
            ) from None
        check_finite(sigma, "sigma_m")
        if np.any(sigma <= 0):
            raise ValueError(f"`sigma_m` must be > 0; smallest value is {sigma.min():g}")
        sigma_min = float(np.min(sigma))
        weight = np.square(sigma_min / sigma)  # relative weights: only ratios matter
    design = np.ones((n, 1)) if model == "offset" else np.stack([np.ones(n), true], axis=1)
    if model == "affine" and np.ptp(true) == 0:
        raise ValueError("`true_m` must hold at least two distinct distances for model='affine'")
    target = measured - true
    root = np.sqrt(weight)
    solution, *_ = np.linalg.lstsq(design * root[:, None], target * root, rcond=None)
    residual = target - design @ solution
    # Parameter covariance: (A^T W A)^-1, scaled by the residual variance when sigma is unknown.
    cov = np.linalg.inv(design.T @ (design * weight[:, None]))
    # Standard deviations: the offset's in metres, the scale error's dimensionless.
    if sigma_m is None:
        cov = cov * float(np.sum(weight * residual**2) / (n - params))
        std = np.sqrt(np.diag(cov)) * [unit, 1.0][:params]
    else:  # back from the relative weights: sigma_min per unit weight
        std = np.sqrt(np.diag(cov)) * [sigma_min, sigma_min / unit][:params]
    return RangeBiasCalibration(
        bias_m=float(solution[0]) * unit,
        bias_std_m=float(std[0]),
        scale_error=0.0 if model == "offset" else float(solution[1]),
        scale_error_std=0.0 if model == "offset" else float(std[1]),
        residual_std_m=float(np.sqrt(np.mean(residual**2))) * unit,
        n_samples=n,
        model=model,
    )
