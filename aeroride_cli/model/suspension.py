"""Spring, bump stop and damper at the wheel (paper eqs. 25-28, docs/model.md).

References
----------
.. [1] Marchesin F.P. et al., High downforce race car vertical dynamics: aerodynamic
   index, Vehicle System Dynamics (2017), eqs. 25-28.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroride_cli.model.car import Axle

FloatArray = NDArray[np.float64]


def spring_force(s: ArrayLike, rate: float, gap: float,
                 coefficients: tuple[float, float, float, float]) -> FloatArray:
    """Spring plus bump-stop force at the spring (paper eq. 25).

    Parameters
    ----------
    s : array_like
        Spring compression from static. [m]
    rate : float
        Spring rate. [N/m]
    gap : float
        Bump-stop gap from static. [m]
    coefficients : tuple of 4 floats
        Bump-stop polynomial a1..a4. [N/m^k]

    Returns
    -------
    numpy.ndarray
        Force increment from static. [N]
    """
    s = np.asarray(s, dtype=float)
    e = np.maximum(s - gap, 0.0)
    a1, a2, a3, a4 = coefficients
    return rate * s + e * (a1 + e * (a2 + e * (a3 + e * a4)))


def spring_rate(s: ArrayLike, rate: float, gap: float,
                coefficients: tuple[float, float, float, float]) -> FloatArray:
    """Derivative of :func:`spring_force` with respect to compression. [N/m]

    At exactly ``s == gap`` the right derivative (bump stop engaged) is returned.
    """
    s = np.asarray(s, dtype=float)
    engaged = s >= gap
    e = np.maximum(s - gap, 0.0)
    a1, a2, a3, a4 = coefficients
    bump = a1 + e * (2 * a2 + e * (3 * a3 + e * 4 * a4))
    return rate + np.where(engaged, bump, 0.0)


def wheel_force(x: ArrayLike, axle: Axle) -> FloatArray:
    """Axle suspension force at the wheels for wheel bump travel ``x``. [N]

    ``F_w(x) = n F_spring(x / MR) / MR`` with ``n`` corners (paper eqs. 26-28).

    Parameters
    ----------
    x : array_like
        Wheel bump travel from static (wheel towards body). [m]
    axle : Axle
    """
    mr = axle.motion_ratio
    return axle.corners * spring_force(np.asarray(x, float) / mr, axle.spring_rate,
                                       axle.bump_gap, axle.bump_coefficients) / mr


def wheel_rate(x: ArrayLike, axle: Axle) -> FloatArray:
    """Axle wheel rate ``dF_w/dx`` at wheel bump travel ``x``. [N/m]"""
    mr = axle.motion_ratio
    return axle.corners * spring_rate(np.asarray(x, float) / mr, axle.spring_rate,
                                      axle.bump_gap, axle.bump_coefficients) / mr**2


@lru_cache(maxsize=1024)
def bump_stop_monotonic_limit(axle: Axle) -> float:
    """Wheel travel beyond which the spring + bump-stop force stops increasing. [m]

    A bump-stop polynomial with negative coefficients softens at large
    compression; past the first zero of ``dF/ds`` the model is outside the range
    the polynomial was fitted for. Returns ``inf`` when the rate stays positive.
    """
    a1, a2, a3, a4 = axle.bump_coefficients
    # rate(e) = K + a1 + 2 a2 e + 3 a3 e^2 + 4 a4 e^3 for e = s - gap >= 0
    poly = np.array([4 * a4, 3 * a3, 2 * a2, axle.spring_rate + a1])
    if not np.all(np.isfinite(poly)):
        return axle.bump_gap * axle.motion_ratio
    if axle.spring_rate + a1 <= 0:
        return axle.bump_gap * axle.motion_ratio
    nz = np.flatnonzero(poly != 0)
    if nz.size == 0 or nz[0] == 3:
        return float("inf")
    lead = poly[nz[0]:]
    try:
        roots = np.roots(lead / np.max(np.abs(lead)))
    except np.linalg.LinAlgError:
        return axle.bump_gap * axle.motion_ratio
    real = roots[np.abs(roots.imag) < 1e-12 * np.maximum(1.0, np.abs(roots))].real
    real = real[real > 0]
    if real.size == 0:
        return float("inf")
    return float((axle.bump_gap + real.min()) * axle.motion_ratio)
