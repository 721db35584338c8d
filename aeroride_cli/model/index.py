"""Pitch moment index (PMI) and aerobalance index (ABI) over a circuit's speed range
(paper section 4, Fig. 9; docs/model.md).

``PMI = integral_{V_min}^{V_max} sigma^2_M(V) dV`` by the trapezoidal rule on the
analysis grid: grid speeds ``0, s, 2s, ...`` inside ``[V_min, V_max]`` plus ``V_min``
and ``V_max`` themselves. Speeds whose result is not valid (no trim, floor contact,
bump stop past its range, a tyre or bump stop in tension, non-finite variance) are
left out of the trapezoid and reported.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

_TOL = 1e-6


def on_grid(speed: FloatArray, step: float) -> BoolArray:
    """Speeds that are multiples of ``step`` (to 1e-6 of a step)."""
    k = speed / step
    return np.abs(k - np.round(k)) < _TOL


def range_selection(speed: FloatArray, step: float, v_min: float, v_max: float) -> BoolArray:
    """Analysis speeds used for the index of ``[v_min, v_max]`` at grid step ``step``.

    Parameters
    ----------
    speed : numpy.ndarray
        Increasing analysis speeds (grid plus extra speeds). [m/s]
    step : float
        Grid step. [m/s]
    v_min, v_max : float
        Range ends; they must be among ``speed``. [m/s]
    """
    tol = _TOL * step
    inside = (speed >= v_min - tol) & (speed <= v_max + tol)
    ends = (np.abs(speed - v_min) < tol) | (np.abs(speed - v_max) < tol)
    return inside & (on_grid(speed, step) | ends)


def speed_index(speed: FloatArray, density: FloatArray, valid: BoolArray, step: float,
                v_min: float, v_max: float, selection: BoolArray | None = None
                ) -> tuple[float, BoolArray]:
    """Trapezoid of ``density`` over the valid analysis speeds of a range.

    ``selection`` is :func:`range_selection` of the same arguments when the caller
    already has it.

    Returns
    -------
    index : float
        ``integral density dV`` [unit^2 m/s]; NaN when fewer than two valid speeds.
    used : numpy.ndarray of bool
        The speeds that entered the trapezoid.
    """
    sel = range_selection(speed, step, v_min, v_max) if selection is None else selection
    used = sel & valid & np.isfinite(density)
    if np.count_nonzero(used) < 2:
        return float("nan"), used
    return float(np.trapezoid(density[used], speed[used])), used


def damping_crossings(speed: FloatArray, damping_ratio: FloatArray, v_min: float,
                      v_max: float) -> list[float]:
    """Speeds inside a range where a mode's damping ratio changes sign. [m/s]

    Linear interpolation between analysis speeds; ``damping_ratio`` has shape
    ``(n, modes)``.
    """
    z0, z1 = damping_ratio[:-1], damping_ratio[1:]
    with np.errstate(invalid="ignore"):
        cross = np.isfinite(z0) & np.isfinite(z1) & ((z0 > 0) != (z1 > 0))
    i, _ = np.nonzero(cross)
    a, b = z0[cross], z1[cross]
    vc = speed[i] + (speed[i + 1] - speed[i]) * a / (a - b)
    return sorted(float(x) for x in vc if v_min <= x <= v_max)


def time_weights(time: ArrayLike, speed: ArrayLike, step: float
                 ) -> tuple[FloatArray, FloatArray]:
    """Time at each grid speed of a logged lap (docs/model.md).

    Each interval ``[t_k, t_k+1]`` adds its duration to the grid speed (a multiple of
    ``step``) nearest to its mean speed ``(v_k + v_k+1) / 2``; a tie goes to the lower
    one.

    Parameters
    ----------
    time : array_like, shape (n,)
        Sample times, strictly increasing. [s]
    speed : array_like, shape (n,)
        Speeds at the samples. [m/s]
    step : float
        Grid step. [m/s]

    Returns
    -------
    grid_speed : numpy.ndarray
        The grid speeds that get time, increasing. [m/s]
    fraction : numpy.ndarray
        Their share of the lap time (sums to 1). [-]
    """
    t = np.asarray(time, dtype=float)
    v = np.asarray(speed, dtype=float)
    dt = np.diff(t)
    mean = 0.5 * (v[:-1] + v[1:])
    # Nearest multiple, ties to the lower: ceil(x - 1/2); the tolerance keeps a tie
    # that rounding put a hair above the half (km/h -> m/s) a tie.
    k = np.ceil(mean / step - 0.5 - _TOL).astype(np.int64)
    k = np.maximum(k, 0)
    idx, inverse = np.unique(k, return_inverse=True)
    total = np.zeros(idx.size)
    np.add.at(total, inverse, dt)
    return idx * step, total / dt.sum()


def time_weighted(grid_speed: FloatArray, fraction: FloatArray, speed: FloatArray,
                  density: FloatArray, valid: BoolArray) -> tuple[float, FloatArray]:
    """``sum_i w_i density(V_i)`` over the weighted grid speeds (docs/model.md).

    Parameters
    ----------
    grid_speed, fraction : from :func:`time_weights`. [m/s, -]
    speed, density, valid : the analysis speeds, the density there and its validity.

    Returns
    -------
    value : float
        NaN when a weighted speed is missing, not valid or not finite.
    missing : numpy.ndarray
        The weighted grid speeds without a valid finite density. [m/s]
    """
    pos = np.searchsorted(speed, grid_speed)
    pos = np.clip(pos, 0, max(speed.size - 1, 0))
    lower = np.clip(pos - 1, 0, None)
    near = np.where(np.abs(speed[lower] - grid_speed) < np.abs(speed[pos] - grid_speed),
                    lower, pos)
    found = np.abs(speed[near] - grid_speed) < 1e-9 * max(1.0, float(grid_speed.max(initial=1)))
    ok = found & valid[near] & np.isfinite(density[near])
    if not np.all(ok):
        return float("nan"), grid_speed[~ok]
    return float(np.sum(fraction * density[near])), grid_speed[:0]
