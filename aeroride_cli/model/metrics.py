"""Road holding, clearance and stability margin beside the index (docs/model.md).

Every metric uses the speeds and the trapezoidal rule of the pitch moment index
(:mod:`aeroride_cli.model.index`): the grid speeds inside the circuit's range plus the
range ends. A metric of a range with any excluded speed is undefined (None): a setup
must not look better because part of the circuit could not be evaluated.

- mean axle tyre load ``F_t,f(V) = g (m_s b / L + m_uf) + F_af(V)`` (``m_uf`` the axle's
  unsprung mass, both corners), rear alike: :func:`aeroride_cli.model.trim.tyre_loads`,
  carried by every trim;
- contact-patch-load index ``CPLI = integral sigma^2_dFt dV`` [N^2 m/s];
- contact-patch-load variation ``sqrt(integral sigma^2_dFt / F_t^2 dV / (V_max - V_min))``
  [-];
- ride-height RMS ``sqrt(integral sigma^2_h dV / (V_max - V_min))`` [m];
- minimum dynamic clearance ``min (h(V) - 3 sigma_h(V))`` over the range's speeds [m];
- the least damping ratio of any mode over the range's speeds, and its speed;
- over a logged lap with time fractions ``w_i`` at grid speeds ``V_i``
  (:func:`aeroride_cli.model.index.time_weights`), the time-weighted contact-patch-load
  variation ``sqrt(sum_i w_i sigma^2_dFt(V_i) / F_t(V_i)^2)`` [-].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from aeroride_cli.model.index import range_selection, time_weighted

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Metric names, as the JSON keys and table columns name them.
METRICS: tuple[str, ...] = (
    "cpli_front", "cpli_rear", "cpl_variation_front", "cpl_variation_rear",
    "ride_height_rms_front", "ride_height_rms_rear", "min_clearance_front",
    "min_clearance_rear", "min_damping_ratio",
)
#: Metrics where a larger value is better (the others: smaller is better).
HIGHER_IS_BETTER: frozenset[str] = frozenset(
    {"min_clearance_front", "min_clearance_rear", "min_damping_ratio"})


@dataclass(frozen=True)
class RoadHolding:
    """Road-holding, clearance and damping metrics of one car on one speed range.

    Scalars are None when the range has an excluded speed (or fewer than two speeds).

    Attributes
    ----------
    speed : (k,) the range's speeds (index grid plus the range ends). [m/s]
    tyre_load_front_var, tyre_load_rear_var : (k,) ``sigma^2_dFt``, NaN where
        excluded. [N^2]
    ride_height_front_var, ride_height_rear_var : (k,) ``sigma^2_h``. [m^2]
    cpli_front, cpli_rear : [N^2 m/s]
    cpl_variation_front, cpl_variation_rear : [-]
    ride_height_rms_front, ride_height_rms_rear : [m]
    min_clearance_front, min_clearance_rear : [m]
    min_damping_ratio : [-]
    min_damping_speed : [m/s]
    """

    speed: FloatArray
    tyre_load_front_var: FloatArray
    tyre_load_rear_var: FloatArray
    ride_height_front_var: FloatArray
    ride_height_rear_var: FloatArray
    cpli_front: float | None
    cpli_rear: float | None
    cpl_variation_front: float | None
    cpl_variation_rear: float | None
    ride_height_rms_front: float | None
    ride_height_rms_rear: float | None
    min_clearance_front: float | None
    min_clearance_rear: float | None
    min_damping_ratio: float | None
    min_damping_speed: float | None

    def metric(self, name: str) -> float | None:
        """A metric by its name in :data:`METRICS` (SI)."""
        if name not in METRICS:
            raise KeyError(name)
        value: float | None = getattr(self, name)
        return value


def road_holding(speed: FloatArray, valid: BoolArray, step: float, v_min: float,
                 v_max: float, *, tyre_load_var: tuple[FloatArray, FloatArray],
                 ride_height_var: tuple[FloatArray, FloatArray],
                 tyre_load_mean: tuple[FloatArray, FloatArray],
                 ride_height: tuple[FloatArray, FloatArray],
                 damping_ratio: FloatArray, selection: BoolArray | None = None
                 ) -> RoadHolding:
    """The metrics of a speed range from per-speed variances and trims.

    Parameters
    ----------
    speed : (n,) increasing analysis speeds; ``v_min`` and ``v_max`` among them. [m/s]
    valid : (n,) speeds usable for an index.
    step : grid step of the index. [m/s]
    v_min, v_max : range ends. [m/s]
    tyre_load_var : (front, rear) ``sigma^2_dFt`` per speed. [N^2]
    ride_height_var : (front, rear) ``sigma^2_h`` per speed. [m^2]
    tyre_load_mean : (front, rear) mean axle tyre load per speed. [N]
    ride_height : (front, rear) trim ride height per speed. [m]
    damping_ratio : (n, modes) damping ratios (NaN: no such mode). [-]
    selection : (n,) :func:`~aeroride_cli.model.index.range_selection` of ``speed``,
        ``step``, ``v_min``, ``v_max``, when the caller already has it.
    """
    v = np.asarray(speed, dtype=float)
    sel = range_selection(v, step, v_min, v_max) if selection is None else selection
    ok = np.asarray(valid, dtype=bool)[sel]
    vs = v[sel]
    arrays = [np.asarray(x, dtype=float)[sel] for x in (*tyre_load_var, *ride_height_var)]
    loads = [np.asarray(x, dtype=float)[sel] for x in tyre_load_mean]
    heights = [np.asarray(x, dtype=float)[sel] for x in ride_height]
    zeta = np.asarray(damping_ratio, dtype=float)[sel]
    shown = [np.where(ok, a, np.nan) for a in arrays]
    finite = ok & np.all(np.isfinite(np.stack(arrays + loads + heights)), axis=0)
    complete = vs.size >= 2 and bool(np.all(finite)) and v_max > v_min
    if not complete:
        return RoadHolding(vs, shown[0], shown[1], shown[2], shown[3], None, None, None, None,
                           None, None, None, None, None, None)
    span = v_max - v_min
    tf, tr, hf, hr = arrays
    cpli = [float(np.trapezoid(x, vs)) for x in (tf, tr)]
    cplv = [float(np.sqrt(np.trapezoid(x / ft ** 2, vs) / span))
            for x, ft in ((tf, loads[0]), (tr, loads[1]))]
    rms = [float(np.sqrt(np.trapezoid(x, vs) / span)) for x in (hf, hr)]
    clear = [float(np.min(h - 3.0 * np.sqrt(x))) for h, x in ((heights[0], hf),
                                                               (heights[1], hr))]
    zmin: float | None = None
    zspeed: float | None = None
    if np.any(np.isfinite(zeta)):
        per_speed = np.nanmin(np.where(np.isfinite(zeta), zeta, np.inf), axis=1)
        i = int(np.argmin(per_speed))
        zmin, zspeed = float(per_speed[i]), float(vs[i])
    return RoadHolding(vs, shown[0], shown[1], shown[2], shown[3], cpli[0], cpli[1], cplv[0],
                       cplv[1], rms[0], rms[1], clear[0], clear[1], zmin, zspeed)


def ratio(value: float | None, baseline: float | None) -> float | None:
    """``value / baseline``; None when either is None or not finite, or the baseline
    is not positive (a ratio to a negative clearance has no meaning)."""
    if value is None or baseline is None:
        return None
    if not (np.isfinite(value) and np.isfinite(baseline)) or baseline <= 0:
        return None
    return float(value / baseline)


def normalised(result: RoadHolding, baseline: RoadHolding) -> dict[str, float | None]:
    """``{metric}_normalised`` ratios of every metric in :data:`METRICS`."""
    return {f"{m}_normalised": ratio(result.metric(m), baseline.metric(m)) for m in METRICS}


def cpl_variation_time_weighted(grid_speed: FloatArray, fraction: FloatArray,
                                speed: FloatArray, tyre_load_var: FloatArray,
                                tyre_load_mean: FloatArray, valid: BoolArray
                                ) -> tuple[float, FloatArray]:
    """``sqrt(sum_i w_i sigma^2_dFt(V_i) / F_t(V_i)^2)`` over a lap's weighted grid speeds.

    Parameters
    ----------
    grid_speed, fraction : (m,) from :func:`aeroride_cli.model.index.time_weights`: the
        grid speeds the lap spends time at and their share of the lap time. [m/s, -]
    speed : (n,) increasing analysis speeds, ``grid_speed`` among them. [m/s]
    tyre_load_var : (n,) axle tyre-load variance ``sigma^2_dFt`` per speed. [N^2]
    tyre_load_mean : (n,) mean axle tyre load ``F_t`` per speed. [N]
    valid : (n,) speeds with a usable result.

    Returns
    -------
    value : float
        The lap's RMS tyre-load fluctuation relative to the mean load [-]; NaN when a
        weighted speed is missing, not valid, or its ratio is not finite.
    missing : numpy.ndarray
        The weighted grid speeds without a valid finite ratio. [m/s]
    """
    var = np.asarray(tyre_load_var, dtype=float)
    mean = np.asarray(tyre_load_mean, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        density = var / mean ** 2
    value, missing = time_weighted(grid_speed, fraction, np.asarray(speed, dtype=float),
                                   density, np.asarray(valid, dtype=bool))
    if not np.isfinite(value) or value < 0:
        return float("nan"), missing
    return float(np.sqrt(value)), missing
