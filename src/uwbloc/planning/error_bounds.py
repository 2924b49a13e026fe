"""Localisation error bounds of Betti Sorbelli & Pinotti 2018 (Eqs. 4-10).

Notation: ``eps_s`` the slant precision (the *maximum* slant error), ``h`` the drone altitude,
``d`` a ground distance, ``d_min`` the smallest ground distance a planner allows, ``I_w`` the
inter-way-point distance, ``beta_min`` the smallest angle between the lines sensor -> way-point.
All lengths in metres, angles in radians.

* Eq. 4: ``e_d(d) = eps_s sqrt(1 + h^2 / d^2)`` (ground error at ground distance d)
* Eq. 5: ``eps_d = e_d(d_min)``
* Eq. 6: ``eps_L = eps_d / sin(beta_min / 2)``
* Eq. 7: DIR's ``beta_min >= pi/3 - 2 theta``, ``theta = arctan(I_w / (2 d_min))``
* Eq. 8: DIR's ``eps_L``, which equals Eq. 6 with Eq. 7's ``beta_min``
* Eq. 9: OMNI's ``beta_min >= 2 arctan(u)``, ``u = (d_min/2) / (sqrt(3) d_min/2 + 2 I_w)``
* Eq. 10: OMNI's ``eps_L``, Eq. 6 with Eq. 9's ``beta_min``
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq

from uwbloc._validation import FloatArray, as_float_array, check_choice, check_positive_scalar

__all__ = [
    "dir_beta_min",
    "dir_error_bound",
    "dmin_for_target",
    "ground_error",
    "localization_precision",
    "max_ground_error",
    "omni_beta_min",
    "omni_error_bound",
]

_SQRT3 = np.sqrt(3.0)


def _positive(value: ArrayLike, name: str, *, allow_zero: bool = False) -> FloatArray:
    array = as_float_array(value, name)
    if not np.all(np.isfinite(array)):
        raise ValueError(f"`{name}` must be finite")
    if np.any(array < 0) or (not allow_zero and np.any(array == 0)):
        raise ValueError(f"`{name}` must be {'>= 0' if allow_zero else '> 0'}")
    return array


def ground_error(eps_s_m: ArrayLike, altitude_m: ArrayLike, ground_m: ArrayLike) -> FloatArray:
    """Eq. 4: the ground error of a slant error ``eps_s`` at ground distance ``d``."""
    eps = _positive(eps_s_m, "eps_s_m", allow_zero=True)
    h = _positive(altitude_m, "altitude_m", allow_zero=True)
    d = _positive(ground_m, "ground_m")
    return eps * np.sqrt(1.0 + (h / d) ** 2)


def max_ground_error(eps_s_m: ArrayLike, altitude_m: ArrayLike, d_min_m: ArrayLike) -> FloatArray:
    """Eq. 5: ``eps_d``, the largest ground error over distances >= ``d_min``."""
    return ground_error(eps_s_m, altitude_m, d_min_m)


def localization_precision(eps_d_m: ArrayLike, beta_min_rad: ArrayLike) -> FloatArray:
    """Eq. 6: ``eps_L = eps_d / sin(beta_min / 2)``, for ``0 < beta_min <= pi/3``."""
    eps_d = _positive(eps_d_m, "eps_d_m", allow_zero=True)
    beta = _positive(beta_min_rad, "beta_min_rad")
    if np.any(beta > np.pi / 3 + 1e-12):
        raise ValueError("`beta_min_rad` must be <= pi/3 (the best possible geometry)")
    return eps_d / np.sin(beta / 2.0)


def _dir_ratio(d_min_m: ArrayLike, iw_m: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """``(d_min, t = I_w / (2 d_min))``, raising unless ``t < 1/sqrt(3)`` (beta_min > 0)."""
    d = _positive(d_min_m, "d_min_m")
    t = _positive(iw_m, "iw_m") / (2.0 * d)
    if np.any(t >= 1.0 / _SQRT3):
        raise ValueError(
            "DIR needs `iw_m` / (2 `d_min_m`) < 1/sqrt(3), i.e. d_min > 0.866 I_w (beta_min > 0)"
        )
    return d, t


def dir_beta_min(d_min_m: ArrayLike, iw_m: ArrayLike) -> FloatArray:
    """Eq. 7: DIR's ``beta_min = pi/3 - 2 arctan(I_w / (2 d_min))``.

    Needs ``I_w / (2 d_min) < 1/sqrt(3)``.
    """
    _, t = _dir_ratio(d_min_m, iw_m)
    return np.pi / 3.0 - 2.0 * np.arctan(t)


def dir_error_bound(
    eps_s_m: ArrayLike, altitude_m: ArrayLike, d_min_m: ArrayLike, iw_m: ArrayLike
) -> FloatArray:
    """Eq. 8: DIR's ``eps_L = eps_s sqrt(1 + h^2/d^2) 2 sqrt(1 + t^2) / (1 - sqrt(3) t)``."""
    d, t = _dir_ratio(d_min_m, iw_m)
    return ground_error(eps_s_m, altitude_m, d) * 2.0 * np.sqrt(1.0 + t * t) / (1.0 - _SQRT3 * t)


def omni_beta_min(d_min_m: ArrayLike, iw_m: ArrayLike) -> FloatArray:
    """Eq. 9: OMNI's ``beta_min = 2 arctan((d_min/2) / (sqrt(3) d_min/2 + 2 I_w))``."""
    d = _positive(d_min_m, "d_min_m", allow_zero=True)
    iw = _positive(iw_m, "iw_m", allow_zero=True)
    return 2.0 * np.arctan((d / 2.0) / (_SQRT3 * d / 2.0 + 2.0 * iw))


def omni_error_bound(
    eps_s_m: ArrayLike, altitude_m: ArrayLike, d_min_m: ArrayLike, iw_m: ArrayLike
) -> FloatArray:
    """Eq. 10: OMNI's ``eps_L = eps_s sqrt(1 + h^2/d^2) sqrt(1 + u^2) / u``."""
    d = _positive(d_min_m, "d_min_m")
    iw = _positive(iw_m, "iw_m", allow_zero=True)
    u = (d / 2.0) / (_SQRT3 * d / 2.0 + 2.0 * iw)
    return ground_error(eps_s_m, altitude_m, d) * np.sqrt(1.0 + u * u) / u


def dmin_for_target(
    planner: Literal["dir", "omni"],
    target_eps_l_m: float,
    *,
    eps_s_m: float,
    altitude_m: float,
    iw_m: float,
    d_max_m: float | None = None,
) -> float:
    """The smallest ``d_min`` whose bound (Eq. 8 or 10) meets ``target_eps_l_m``.

    Both bounds fall strictly with ``d_min`` towards ``2 eps_s``, so the root is unique; it is
    found with :func:`scipy.optimize.brentq`. Raises ``ValueError`` when the target is not
    reachable (``<= 2 eps_s``), or when ``d_max_m`` is given and the resulting ``d_min`` leaves no
    room between scans (``d_min >= d_max - 2 I_w``, i.e. ``H <= 0``).
    """
    check_choice(planner, "planner", ("dir", "omni"))
    target = check_positive_scalar(target_eps_l_m, "target_eps_l_m")
    eps = check_positive_scalar(eps_s_m, "eps_s_m")
    h = check_positive_scalar(altitude_m, "altitude_m", allow_zero=True)
    iw = check_positive_scalar(iw_m, "iw_m")
    if target <= 2.0 * eps:
        raise ValueError(
            f"`target_eps_l_m` = {target:g} m is unreachable: both bounds stay above "
            f"2 eps_s = {2 * eps:g} m for every d_min"
        )
    bound = dir_error_bound if planner == "dir" else omni_error_bound
    low = (_SQRT3 / 2.0) * iw * (1.0 + 1e-9) if planner == "dir" else 1e-9 * max(iw, 1.0)

    def excess(d: float) -> float:
        return float(bound(eps, h, d, iw)) - target

    if excess(low) <= 0:
        # A loose target: the bound meets it already at the smallest d_min the planner allows.
        d_min = low
    else:
        d_min = _root(excess, low)
    if d_max_m is not None and d_min >= float(d_max_m) - 2.0 * iw:
        raise ValueError(
            f"`target_eps_l_m` = {target:g} m needs d_min = {d_min:.2f} m, but d_max - 2 I_w = "
            f"{float(d_max_m) - 2 * iw:.2f} m: no room between scans (H <= 0)"
        )
    return d_min


def _root(excess: Callable[[float], float], low: float) -> float:
    """The d_min in (low, ...) where ``excess`` (falling, positive at ``low``) crosses 0."""
    high = max(2.0 * low, 1.0)
    while excess(high) > 0:
        high *= 2.0
        if high > 1e9:  # pragma: no cover - unreachable for a target above 2 eps_s
            raise ValueError("`target_eps_l_m` not reached for any d_min below 1e9 m")
    return float(brentq(excess, low, high, xtol=1e-12, rtol=1e-14))
