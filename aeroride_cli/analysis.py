"""Library entry points: trim sweep, modes, frequency response and the index for one
setup. Pure functions of SI dataclasses; no files, tables or plots here.

The work of a setup is done once over the whole speed grid
(:func:`variance_density`) and integrated for each track afterwards
(:func:`index_from_density`), so a sweep over several circuits trims, linearises
and integrates each car once.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroride_cli.model.car import Car, Settings, Track, speed_grid
from aeroride_cli.model.index import (
    damping_crossings,
    on_grid,
    range_selection,
    speed_index,
    time_weighted,
    time_weights,
)
from aeroride_cli.model.linearise import OUTPUTS, LinearModel, linearize
from aeroride_cli.model.metrics import (
    METRICS,
    RoadHolding,
    cpl_variation_time_weighted,
    road_holding,
)
from aeroride_cli.model.metrics import normalised as normalised_metrics
from aeroride_cli.model.modes import Modes, eigen, modal_analysis, track_modes
from aeroride_cli.model.response import ModalForm, frequency_response, modal_form
from aeroride_cli.model.response import variance_densities as _variance_densities
from aeroride_cli.model.road import road_class_gd0
from aeroride_cli.model.trim import TrimResult, find_operating_point, find_operating_points

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Outputs whose variance density is integrated into an index.
INDEX_OUTPUTS = ("pitch_moment", "aerobalance")
#: Outputs of the road-holding and clearance metrics (docs/model.md), evaluated
#: in the same frequency integral as the index outputs.
ROAD_HOLDING_OUTPUTS = ("tyre_load_front", "tyre_load_rear", "ride_height_front",
                        "ride_height_rear")

#: Relative PMI change between the step and the half step above which the index is
#: reported as grid-dependent.
GRID_DEPENDENCE_LIMIT = 0.01

#: Names of the per-speed computation failures, as every output writes them (the
#: ``status`` column of the tables).
NOT_CONVERGED = "trim not converged"
FLOOR_CONTACT = "floor contact"
BUMP_STOP_SOFTENING = "bump stop past its monotonic range"
TYRE_LIFT = "tyre lift"
BUMP_STOP_TENSION = "bump stop in tension"
UNSTABLE = "unstable"
NON_FINITE = "non-finite result"

#: Why a speed is left out of an index: JSON ``reason`` code -> words for people. A
#: trim past a bump stop's monotonic range is ``trim_failed``: it is not a trim of the
#: bump stop the polynomial describes.
EXCLUSION_REASONS: dict[str, str] = {
    "trim_failed": "trim failed",
    "floor_contact": "floor contact",
    "tyre_lift": "tyre lift",
    "bump_stop_tension": "bump stop in tension",
    "not_finite": "non-finite result",
}

#: The lap-time-weighted indices of a track with a logged lap (docs/model.md):
#: fields of :class:`IndexResult`, JSON keys and table columns.
TIME_WEIGHTED: tuple[str, ...] = ("pmi_time_weighted", "abi_time_weighted",
                                  "cpl_variation_front_time_weighted",
                                  "cpl_variation_rear_time_weighted")
#: Fields of :class:`IndexResult` that are numbers to compare; all of them are None
#: when the index is incomplete (:func:`withhold_incomplete`).
COMPARABLE_FIELDS: tuple[str, ...] = ("pmi", "abi", "pmi_half_step", "abi_half_step",
                                      "pmi_normalised", "abi_normalised", *TIME_WEIGHTED,
                                      *(f"{k}_normalised" for k in TIME_WEIGHTED))


def analysis_speeds(settings: Settings, tracks: tuple[Track, ...] = (),
                    half_step: bool = False, full_grid: bool = True) -> FloatArray:
    """Analysis speeds: the grid plus every track's range ends. [m/s]

    Parameters
    ----------
    half_step : bool
        Add the grid at half the step inside the tracks' speed ranges (for
        ``pmi_half_step``).
    full_grid : bool
        Keep the grid speeds outside the tracks' ranges (for plots over the whole
        speed range); without it only the speeds an index needs are kept.
    """
    ends: list[float] = list(settings.extra_speeds)
    traced: list[float] = []
    for t in tracks:
        ends += [t.speed_min, t.speed_max]
        traced += list(trace_speeds(t, settings.speed_step))
    ends += traced
    extra = np.array(ends)
    if half_step and tracks:
        hi = max(t.speed_max for t in tracks)
        half = speed_grid(settings.speed_step / 2, hi)
        inside = np.zeros(half.size, dtype=bool)
        for t in tracks:
            inside |= (half > t.speed_min) & (half < t.speed_max)
        extra = np.concatenate([extra, half[inside]])
    speeds = speed_grid(settings.speed_step, settings.max_speed, extra)
    if not full_grid and tracks:
        keep = np.zeros(speeds.size, dtype=bool)
        for t in tracks:
            keep |= (speeds >= t.speed_min - 1e-9) & (speeds <= t.speed_max + 1e-9)
        for v in traced:
            keep |= np.abs(speeds - v) < 1e-9
        speeds = speeds[keep]
    return speeds


def trace_speeds(track: Track, step: float) -> FloatArray:
    """Grid speeds a track's logged lap gives time to (none without a trace). [m/s]"""
    if track.speed_trace is None:
        return np.zeros(0)
    grid, _ = time_weights(track.speed_trace.time, track.speed_trace.speed, step)
    return grid


@dataclass(frozen=True)
class TimeWeighted:
    """Lap-time-weighted indices of a track with a logged lap (docs/model.md).

    Attributes
    ----------
    pmi, abi : ``sum_i w_i sigma^2(V_i)``: the lap's mean-square pitch-moment
        [N^2 m^2] and aerobalance [-] fluctuation; NaN when a weighted speed has no
        valid result.
    cpl_variation_front, cpl_variation_rear : ``sqrt(sum_i w_i sigma^2_dFt(V_i) /
        F_t(V_i)^2)`` [-]; NaN likewise.
    speed, fraction : the weighted grid speeds [m/s] and their share of the lap time.
    missing : weighted speeds without a valid result. [m/s]
    lap_time : [s]
    """

    pmi: float
    abi: float
    speed: FloatArray
    fraction: FloatArray
    missing: FloatArray
    lap_time: float
    cpl_variation_front: float = float("nan")
    cpl_variation_rear: float = float("nan")


def time_weighted_index(vd: VarianceDensity, track: Track, road_class: str | None = None
                        ) -> TimeWeighted | None:
    """The time-weighted indices of a track's logged lap, or None without a trace.

    ``vd`` must come from :func:`variance_density` with ``track`` among its tracks
    (so every weighted grid speed was evaluated). Uses only the per-speed arrays of
    ``vd`` (variances, mean tyre loads, validity), not its trim.
    """
    trace = track.speed_trace
    if trace is None:
        return None
    gd0 = road_class_gd0((road_class or track.road_class).upper())
    grid, frac = time_weights(trace.time, trace.speed, vd.step)
    pm, missing = time_weighted(grid, frac, vd.speed, vd.pitch_moment * gd0, vd.valid)
    ab, _ = time_weighted(grid, frac, vd.speed, vd.aerobalance * gd0, vd.valid)
    cf, _ = cpl_variation_time_weighted(grid, frac, vd.speed, vd.tyre_load_front * gd0,
                                        vd.tyre_load_mean_front, vd.valid)
    cr, _ = cpl_variation_time_weighted(grid, frac, vd.speed, vd.tyre_load_rear * gd0,
                                        vd.tyre_load_mean_rear, vd.valid)
    return TimeWeighted(pmi=pm, abi=ab, speed=grid, fraction=frac, missing=missing,
                        lap_time=float(trace.time[-1] - trace.time[0]),
                        cpl_variation_front=cf, cpl_variation_rear=cr)


def trim_sweep(car: Car, settings: Settings, tracks: tuple[Track, ...] = ()) -> TrimResult:
    """Quasi-static trim over the analysis grid (paper Fig. 4-5)."""
    return find_operating_point(car, analysis_speeds(settings, tracks))


@dataclass(frozen=True)
class ModesResult:
    """Trim, linear models and modes over the analysis grid.

    ``modes`` are followed across speed by shape continuity (names by shape at the
    lowest speed); ``by_shape`` names them by shape at each speed on its own (the
    paper's convention, used for its markers).
    """

    trim: TrimResult
    model: LinearModel
    modes: Modes
    by_shape: Modes | None = None


def modes(car: Car, settings: Settings, tracks: tuple[Track, ...] = ()) -> ModesResult:
    """Natural frequencies, damping ratios and names of the modes (paper Fig. 7-8).

    The modes are named by shape at the lowest speed and followed across the whole
    speed grid by shape continuity (:func:`~aeroride_cli.model.modes.track_modes`).
    """
    trim = trim_sweep(car, settings, tracks)
    model = linearize(car, trim)
    by_shape = modal_analysis(model, car.a, car.b)
    return ModesResult(trim, model, track_modes(by_shape), by_shape)


@dataclass(frozen=True)
class FrequencyResponse:
    """Frequency response at some speeds.

    Attributes
    ----------
    speed : (n,) [m/s]
    frequency : (m,) [Hz]
    gain : (n, m, p) complex, per metre of road [output unit / m]
    outputs : output names (last axis of ``gain``)
    trim : the operating points
    """

    speed: FloatArray
    frequency: FloatArray
    gain: NDArray[np.complex128]
    outputs: tuple[str, ...]
    trim: TrimResult


def response_frequencies(band: tuple[float, float], n: int = 600) -> FloatArray:
    """Log-spaced display frequencies over a band. [Hz]"""
    return np.geomspace(band[0], band[1], n)


def response(car: Car, speeds: FloatArray, settings: Settings,
             frequency: FloatArray | None = None) -> FrequencyResponse:
    """``H(j 2 pi f)`` of every output at the given speeds (paper Fig. 6, 10).

    The trim at each speed is reached by continuation from rest.
    """
    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    grid = speed_grid(settings.speed_step, float(speeds.max()), speeds)
    trim_all = find_operating_point(car, grid)
    pick = np.array([int(np.argmin(np.abs(grid - s))) for s in speeds])
    trim = _take_trim(trim_all, pick)
    model = linearize(car, trim)
    f = response_frequencies(settings.band) if frequency is None else np.asarray(frequency)
    gain = frequency_response(model, f)
    return FrequencyResponse(speeds, f, gain, model.outputs, trim)


def _take_trim(trim: TrimResult, idx: NDArray[np.intp]) -> TrimResult:
    return TrimResult(**{k: getattr(trim, k)[idx] for k in trim.__dataclass_fields__})


@dataclass(frozen=True)
class VarianceDensity:
    """Variance density of the index outputs over the analysis speeds of one car.

    Variances are per unit ISO 8608 ``G_d(n0)`` (they scale linearly with it).

    Attributes
    ----------
    speed : (n,) analysis speeds (half-step grid plus range ends). [m/s]
    pitch_moment : (n,) ``sigma^2_M / G_d(n0)``. [N^2 m^2 / m^3]
    aerobalance : (n,) ``sigma^2_AB / G_d(n0)``. [1 / m^3]
    converged, floor_contact, bump_stop_softening, unstable : (n,) bool
    damping_ratio : (n, 4) of the named modes
    valid : (n,) speeds usable for the index
    tyre_load_front, tyre_load_rear : (n,) ``sigma^2_dFt / G_d(n0)``. [N^2 / m^3]
    ride_height_front, ride_height_rear : (n,) ``sigma^2_h / G_d(n0)``. [m^2 / m^3]
    tyre_load_mean_front, tyre_load_mean_rear : (n,) mean axle tyre loads at the
        trims. [N]
    trim_ride_height_front, trim_ride_height_rear : (n,) ride heights at the trims
        (kept with or without ``trim``, for the clearance). [m]
    step : the analysis step. [m/s]
    tyre_lift, bump_stop_tension : (n,) bool, the trim's flags (kept with or without
        ``trim``)
    trim : the operating points, or None when they were not kept (a sweep without
        ``--out``: the tables need only the flags)
    """

    car: str
    speed: FloatArray
    pitch_moment: FloatArray
    aerobalance: FloatArray
    converged: BoolArray
    floor_contact: BoolArray
    bump_stop_softening: BoolArray
    unstable: BoolArray
    damping_ratio: FloatArray
    valid: BoolArray
    tyre_load_front: FloatArray
    tyre_load_rear: FloatArray
    ride_height_front: FloatArray
    ride_height_rear: FloatArray
    tyre_load_mean_front: FloatArray
    tyre_load_mean_rear: FloatArray
    trim_ride_height_front: FloatArray
    trim_ride_height_rear: FloatArray
    step: float
    tyre_lift: BoolArray
    bump_stop_tension: BoolArray
    trim: TrimResult | None = field(repr=False)

    @property
    def operating_points(self) -> TrimResult:
        """:attr:`trim`, for plots and tables of the operating points.

        Raises
        ------
        ValueError
            When the density was computed without them (``keep_trim=False``).
        """
        if self.trim is None:
            raise ValueError(f"the variance density of {self.car!r} was computed without "
                             "its operating points (keep_trim=False)")
        return self.trim


def variance_density(car: Car, settings: Settings, tracks: tuple[Track, ...] = (),
                     full_grid: bool = False) -> VarianceDensity:
    """Trim, linearise and integrate over frequency, once for a car (docs/model.md).

    The speeds are those the tracks' indices need (grid speeds inside each range,
    the range ends, and the half-step speeds inside the ranges); with
    ``full_grid`` (or no track) the whole 0-``max_speed`` grid as well, for plots.
    """
    speeds = analysis_speeds(settings, tracks, half_step=True, full_grid=full_grid)
    return variance_density_at(car, settings, speeds)


def variance_density_at(car: Car, settings: Settings, speeds: FloatArray,
                        keep_trim: bool = True, trim: TrimResult | None = None
                        ) -> VarianceDensity:
    """:func:`variance_density` at given increasing speeds [m/s] (a chunk of the grid).

    Every speed is trimmed independently (continuation in dynamic pressure), so the
    result at a speed does not depend on which other speeds are in the chunk.

    Parameters
    ----------
    keep_trim : bool
        Keep the operating points in the result (plots need them, tables do not).
    trim : TrimResult, optional
        The car's trim at ``speeds`` when already known (:func:`shared_trim`).
    """
    return variance_densities_at([car], settings, speeds, keep_trim, [trim])[0]


def variance_densities_at(cars: Sequence[Car], settings: Settings, speeds: FloatArray,
                          keep_trim: bool = True,
                          trims: Sequence[TrimResult | None] | None = None
                          ) -> list[VarianceDensity]:
    """:func:`variance_density_at` of several cars, computed as one stack of speeds.

    The speeds of all the cars go through one trim solve
    (:func:`aeroride_cli.model.trim.find_operating_points`), one eigen-decomposition,
    mode naming and pole-residue form, and one frequency integral
    (:func:`aeroride_cli.model.response.variance_densities`); every operation is per
    speed, so each car gets bit for bit the numbers it gets alone, in fewer, larger
    array operations.

    Parameters
    ----------
    cars : sequence of Car
    speeds : numpy.ndarray
        Increasing speeds, the same for every car. [m/s]
    keep_trim : bool
        Keep the operating points in the results.
    trims : sequence of (TrimResult or None), optional
        Known trims of the cars at ``speeds`` (None: solved here).
    """
    known: list[TrimResult | None] = [None] * len(cars) if trims is None else list(trims)
    missing = [i for i, trim in enumerate(known) if trim is None]
    for i, trim in zip(missing, find_operating_points([cars[i] for i in missing], speeds),
                       strict=True):
        known[i] = trim
    solved = [t for t in known if t is not None]
    fulls = [linearize(car, trim) for car, trim in zip(cars, solved, strict=True)]
    modes_list, forms = _stacked_modes(cars, fulls, INDEX_OUTPUTS + ROAD_HOLDING_OUTPUTS)
    variances = _variance_densities(forms, 1.0, settings.band, settings.refine)
    return [_density(car, settings, speeds, trim, modes_, var, keep_trim)
            for car, trim, modes_, var in zip(cars, solved, modes_list, variances, strict=True)]


def _stacked_modes(cars: Sequence[Car], fulls: Sequence[LinearModel], outputs: tuple[str, ...]
                   ) -> tuple[list[Modes], list[ModalForm]]:
    """Modes and pole-residue forms of several cars' models in one stacked computation.

    Every operation is per speed (the eigen-decomposition, the mode naming, the
    inverse and the products), so each car gets the numbers it gets alone.
    """
    sizes = [m.speed.size for m in fulls]
    bounds = np.cumsum([0] + sizes)

    def cat(name: str) -> FloatArray:
        return np.concatenate([getattr(m, name) for m in fulls])

    # The wheelbase differs between the cars; the stacked model is only decomposed.
    stacked = LinearModel(cat("speed"), cat("A"), cat("B"), cat("C"), cat("D"),
                          fulls[0].outputs, float("nan"))
    eig = eigen(stacked.A)
    a = np.repeat([c.a for c in cars], sizes)[:, None]
    b = np.repeat([c.b for c in cars], sizes)[:, None]
    modes_all = modal_analysis(stacked, a, b, eig)
    form_all = modal_form(stacked.select(outputs), eig)
    modes_list, forms = [], []
    for full, lo, hi in zip(fulls, bounds[:-1], bounds[1:], strict=True):
        cut = slice(int(lo), int(hi))
        modes_list.append(Modes(full.speed, modes_all.eigenvalues[cut],
                                modes_all.frequency[cut], modes_all.damping_ratio[cut],
                                modes_all.unstable[cut], modes_all.pole[cut],
                                None if modes_all.shape is None else modes_all.shape[cut]))
        forms.append(ModalForm(full.speed, form_all.poles[cut], form_all.res_f[cut],
                               form_all.res_r[cut], form_all.D[cut], form_all.direct[cut],
                               full.select(outputs)))
    return modes_list, forms


def _density(car: Car, settings: Settings, speeds: FloatArray, trim: TrimResult,
             modes_: Modes, var: FloatArray, keep_trim: bool) -> VarianceDensity:
    """The :class:`VarianceDensity` of a car from its trim, modes and variances."""
    finite = np.all(np.isfinite(var), axis=1)
    valid = trim.valid & finite
    return VarianceDensity(
        tyre_load_front=var[:, 2], tyre_load_rear=var[:, 3], ride_height_front=var[:, 4],
        ride_height_rear=var[:, 5], tyre_load_mean_front=trim.tyre_load_front,
        tyre_load_mean_rear=trim.tyre_load_rear, trim_ride_height_front=trim.ride_height_front,
        trim_ride_height_rear=trim.ride_height_rear, car=car.name,
        speed=np.asarray(speeds, dtype=float), pitch_moment=var[:, 0],
        aerobalance=var[:, 1], converged=trim.converged, floor_contact=trim.floor_contact,
        bump_stop_softening=trim.bump_stop_softening, unstable=modes_.any_unstable,
        damping_ratio=modes_.damping_ratio, valid=valid, step=settings.speed_step,
        trim=trim if keep_trim else None, tyre_lift=trim.tyre_lift,
        bump_stop_tension=trim.bump_stop_tension)


def concat_densities(parts: list[VarianceDensity]) -> VarianceDensity:
    """Join the densities of consecutive speed chunks of one car."""
    first = parts[0]
    arrays = {}
    for name in ("speed", "pitch_moment", "aerobalance", "converged", "floor_contact",
                 "bump_stop_softening", "unstable", "damping_ratio", "valid", "tyre_lift",
                 "bump_stop_tension", "tyre_load_front", "tyre_load_rear", "ride_height_front",
                 "ride_height_rear", "tyre_load_mean_front", "tyre_load_mean_rear",
                 "trim_ride_height_front", "trim_ride_height_rear"):
        arrays[name] = np.concatenate([getattr(p, name) for p in parts])
    trim = None
    if all(p.trim is not None for p in parts):
        trim = TrimResult(**{k: np.concatenate([getattr(p.trim, k) for p in parts])
                             for k in TrimResult.__dataclass_fields__})
    return VarianceDensity(car=first.car, step=first.step, trim=trim, **arrays)


@dataclass(frozen=True)
class IndexResult:
    """PMI and ABI of one car on one track.

    The index is **complete** when every speed of the range it integrates (the grid
    speeds, the range ends and the half-step speeds of its grid check) was evaluated.
    When it is not, every field of :data:`COMPARABLE_FIELDS` is None and only the
    integrals over the evaluated speeds (``pmi_partial``, ``abi_partial``) are given.

    Attributes
    ----------
    pmi : [N^2 m^2 m/s] or None;  abi : [m/s] or None;  the ``*_half_step`` ones at half
        the step. None when incomplete.
    pmi_partial, abi_partial : the integrals over the evaluated speeds (NaN when fewer
        than two); equal to ``pmi``, ``abi`` when complete.
    complete : every speed of the range was evaluated.
    coverage : fraction of the range's speeds evaluated. [-]
    speed, pitch_moment_var, aerobalance_var : the density used (grid speeds in range).
        [m/s, N^2 m^2, -]
    unstable_speeds, floor_contact_speeds : in range, on the grid. [m/s]
    excluded_speeds : in range (grid and half-step speeds), left out of the index, with
        a reason code of :data:`EXCLUSION_REASONS` each. [m/s]
    step : the grid step; the half-step speeds are ``step / 2`` apart. [m/s]
    grid_dependent : the index changes by more than 1 % at half the step, or a
        damping ratio crosses zero in range; after :func:`normalise`, also when the
        baseline's index is grid-dependent.
    half_step_change : relative change of the (partial) PMI at half the step, signed;
        NaN when there is no PMI. [-]
    damping_crossings : speeds in range where a damping ratio changes sign. [m/s]
    baseline_grid_dependent : the baseline's index is grid-dependent (after
        :func:`normalise`).
    road_holding : tyre-load, ride-height, clearance and damping metrics of the range
        (docs/model.md); its scalars are None when a speed is excluded.
    road_holding_normalised : ``{metric}_normalised`` ratios to a baseline (with
        :func:`normalise`).
    pmi_time_weighted, abi_time_weighted : with a logged lap, ``sum_i w_i sigma^2(V_i)``
        over the lap's time fractions [N^2 m^2, -]; None without a trace or when
        incomplete (a weighted speed without a valid result makes the index incomplete).
    cpl_variation_front_time_weighted, cpl_variation_rear_time_weighted : with a logged
        lap, ``sqrt(sum_i w_i sigma^2_dFt(V_i) / F_t(V_i)^2)`` [-]; None likewise.
    pmi_time_weighted_normalised, ... : their ratios to a baseline (:func:`normalise`).
    lap_time : duration of the logged lap [s]; None without a trace.
    """

    car: str
    track: str
    speed_min: float
    speed_max: float
    road_class: str
    pmi: float | None
    abi: float | None
    pmi_half_step: float | None
    abi_half_step: float | None
    pmi_partial: float
    abi_partial: float
    complete: bool
    coverage: float
    speed: FloatArray
    pitch_moment_var: FloatArray
    aerobalance_var: FloatArray
    unstable_speeds: FloatArray
    floor_contact_speeds: FloatArray
    excluded_speeds: tuple[tuple[float, str], ...]
    step: float
    damping_crossings: tuple[float, ...]
    grid_dependent: bool
    half_step_change: float = float("nan")
    pmi_normalised: float | None = None
    abi_normalised: float | None = None
    baseline_grid_dependent: bool = False
    road_holding: RoadHolding | None = None
    road_holding_normalised: dict[str, float | None] | None = None
    pmi_time_weighted: float | None = None
    abi_time_weighted: float | None = None
    cpl_variation_front_time_weighted: float | None = None
    cpl_variation_rear_time_weighted: float | None = None
    pmi_time_weighted_normalised: float | None = None
    abi_time_weighted_normalised: float | None = None
    cpl_variation_front_time_weighted_normalised: float | None = None
    cpl_variation_rear_time_weighted_normalised: float | None = None
    lap_time: float | None = None

    def metric(self, name: str) -> float | None:
        """An index or metric by name: ``pmi``, ``abi``, a time-weighted index
        (:data:`TIME_WEIGHTED`), a road-holding metric
        (:data:`aeroride_cli.model.metrics.METRICS`, SI) or its ``*_normalised`` ratio.
        None when undefined."""
        if name in TIME_WEIGHTED or name in _TIME_WEIGHTED_RATIOS:
            z: float | None = getattr(self, name)
            return float(z) if z is not None and np.isfinite(z) else None
        if name in ("pmi", "abi"):
            x: float | None = getattr(self, name)
            return float(x) if x is not None and np.isfinite(x) else None
        if name in ("pmi_normalised", "abi_normalised"):
            y: float | None = getattr(self, name)
            return y if y is not None and np.isfinite(y) else None
        if name.endswith("_normalised"):
            if self.road_holding_normalised is None or name not in self.road_holding_normalised:
                if name[:-len("_normalised")] in METRICS:
                    return None
                raise KeyError(name)
            return self.road_holding_normalised[name]
        if name in METRICS:
            return None if self.road_holding is None else self.road_holding.metric(name)
        raise KeyError(name)

    @property
    def warnings(self) -> list[str]:
        """Human-readable warnings about this index: grid dependence, then one line per
        kind of exclusion with its speed ranges, then incompleteness."""
        out = []
        rel = self.half_step_change
        own = abs(rel) > GRID_DEPENDENCE_LIMIT or bool(self.damping_crossings)
        if own:
            msg = "index is grid-dependent"
            if math.isfinite(rel):
                msg += f": PMI changes by {rel * 100:+.1f} % at half the speed step"
            if self.damping_crossings:
                kmh = ", ".join(f"{v * 3.6:.1f}" for v in self.damping_crossings)
                msg += f"; a damping ratio crosses zero at {kmh} km/h"
            out.append(msg)
        if self.baseline_grid_dependent:
            out.append("the baseline's index is grid-dependent: the normalised values depend "
                       "on the speed step")
        for code, text in excluded_ranges(self.excluded_speeds, self.step).items():
            n = sum(1 for _, r in self.excluded_speeds if r == code)
            out.append(f"{n} speed(s) excluded from the index ({code}): "
                       f"{EXCLUSION_REASONS[code]} at {text}")
        if not self.complete:
            lap = ", the time-weighted indices" if self.lap_time is not None else ""
            out.append(f"incomplete index of {self.car!r} on {self.track!r} (coverage "
                       f"{self.coverage * 100:.1f} %): pmi, abi{lap} and every normalised "
                       "value are null; pmi_partial and abi_partial integrate the evaluated "
                       "speeds only and must not be compared")
        return out


_TIME_WEIGHTED_RATIOS = frozenset(f"{k}_normalised" for k in TIME_WEIGHTED)


def excluded_ranges(excluded: tuple[tuple[float, str], ...], step: float
                    ) -> dict[str, str]:
    """``{"floor_contact": "200-216 km/h", ...}``: the speed ranges of each reason, in the
    order of :data:`EXCLUSION_REASONS`.

    Parameters
    ----------
    excluded : tuple of (speed [m/s], reason code)
        As :attr:`IndexResult.excluded_speeds`.
    step : float
        The grid step; excluded speeds at most ``step / 2`` apart (the half-step
        spacing) form one range. [m/s]
    """
    out = {}
    gap = step / 2 * (1 + 1e-6)
    for reason in sorted({r for _, r in excluded}, key=list(EXCLUSION_REASONS).index):
        v = sorted(x for x, r in excluded if r == reason)
        ranges = []
        lo = prev = v[0]
        for x in v[1:]:
            if x - prev > gap:
                ranges.append((lo, prev))
                lo = x
            prev = x
        ranges.append((lo, prev))
        out[reason] = ", ".join(f"{a * 3.6:.12g}" if a == b else f"{a * 3.6:.12g}-{b * 3.6:.12g}"
                                for a, b in ranges) + " km/h"
    return out


def excluded_text(excluded: tuple[tuple[float, str], ...], step: float) -> str:
    """``"floor contact at 200-216 km/h; trim failed at 180 km/h"``, reasons in the order
    of :data:`EXCLUSION_REASONS` (:func:`excluded_ranges`)."""
    return "; ".join(f"{EXCLUSION_REASONS[r]} at {text}"
                     for r, text in excluded_ranges(excluded, step).items())


def exclusion_reasons(vd: VarianceDensity) -> list[str]:
    """Per speed of ``vd``: ``""`` when valid, else the reason code of
    :data:`EXCLUSION_REASONS` (the first that holds, in the order failed trim, floor
    contact, tyre lift, bump stop in tension, past the bump stop's monotonic range
    (``trim_failed``), not finite)."""
    out = []
    for i in range(vd.speed.size):
        if vd.valid[i]:
            out.append("")
        elif not vd.converged[i]:
            out.append("trim_failed")
        elif vd.floor_contact[i]:
            out.append("floor_contact")
        elif vd.tyre_lift[i]:
            out.append("tyre_lift")
        elif vd.bump_stop_tension[i]:
            out.append("bump_stop_tension")
        elif vd.bump_stop_softening[i]:
            out.append("trim_failed")
        else:
            out.append("not_finite")
    return out


def withhold_incomplete(result: IndexResult) -> IndexResult:
    """``result`` with every field of :data:`COMPARABLE_FIELDS` and every road-holding
    metric and ratio None when incomplete."""
    if result.complete:
        return result
    nulls: dict[str, Any] = dict.fromkeys(COMPARABLE_FIELDS)
    if result.road_holding is not None:
        scalars: dict[str, Any] = dict.fromkeys((*METRICS, "min_damping_speed"))
        nulls["road_holding"] = replace(result.road_holding, **scalars)
    if result.road_holding_normalised is not None:
        nulls["road_holding_normalised"] = dict.fromkeys(result.road_holding_normalised)
    return replace(result, **nulls)


def index_from_density(vd: VarianceDensity, track: Track, road_class: str | None = None
                       ) -> IndexResult:
    """Integrate a car's variance density over a track's speed range.

    A speed of the range (grid, range ends, half step) that is not valid is left out and
    listed with its reason (:func:`exclusion_reasons`); the index is then incomplete and
    its comparable numbers are None (:func:`withhold_incomplete`). With a logged lap
    (``track.speed_trace``) the grid speeds the lap spends time at belong to the index
    too (its time-weighted values weight them), inside the range or not.

    Parameters
    ----------
    vd : VarianceDensity
        From :func:`variance_density` with ``track`` among its tracks.
    track : Track
    road_class : str, optional
        ISO 8608 class overriding the track's.

    Raises
    ------
    ValueError
        When the track's range ends, or the grid speeds of its logged lap, are not
        among the analysis speeds.
    """
    cls = (road_class or track.road_class).upper()
    gd0 = road_class_gd0(cls)
    v = vd.speed
    for end in (track.speed_min, track.speed_max):
        if not np.any(np.abs(v - end) < 1e-9):
            raise ValueError(f"track {track.name!r}: speed {end * 3.6:g} km/h is not among "
                             "the analysis speeds; include the track in variance_density")
    weighted = time_weighted_index(vd, track, cls)
    lap = np.zeros(v.size, dtype=bool)
    if weighted is not None:
        lap[_positions(v, weighted.speed, track)] = True
    pm = vd.pitch_moment * gd0
    ab = vd.aerobalance * gd0
    step = vd.step
    lo, hi = track.speed_min, track.speed_max
    valid = vd.valid & np.isfinite(pm) & np.isfinite(ab)
    sel = range_selection(v, step, lo, hi)
    sel_half = range_selection(v, step / 2, lo, hi)        # the step grid and the half step
    pmi, _ = speed_index(v, pm, valid, step, lo, hi, sel)
    abi, _ = speed_index(v, ab, valid, step, lo, hi, sel)
    pmi_h, _ = speed_index(v, pm, valid, step / 2, lo, hi, sel_half)
    abi_h, _ = speed_index(v, ab, valid, step / 2, lo, hi, sel_half)
    reasons = exclusion_reasons(vd)
    used = sel_half | lap
    excluded = tuple((float(v[i]), reasons[i] or "not_finite")
                     for i in np.flatnonzero(used & ~valid))
    n_range = int(np.count_nonzero(used))
    crossings = tuple(damping_crossings(v[sel_half], vd.damping_ratio[sel_half], lo, hi))
    rel = pmi_h / pmi - 1 if np.isfinite(pmi) and pmi > 0 else float("nan")
    holding = road_holding(
        v, valid, step, lo, hi,
        tyre_load_var=(vd.tyre_load_front * gd0, vd.tyre_load_rear * gd0),
        ride_height_var=(vd.ride_height_front * gd0, vd.ride_height_rear * gd0),
        tyre_load_mean=(vd.tyre_load_mean_front, vd.tyre_load_mean_rear),
        ride_height=(vd.trim_ride_height_front, vd.trim_ride_height_rear),
        damping_ratio=vd.damping_ratio, selection=sel)
    lap_values: dict[str, Any] = {}
    if weighted is not None:
        lap_values = {"lap_time": weighted.lap_time, **{
            k: _finite_or_none(x) for k, x in zip(TIME_WEIGHTED, (
                weighted.pmi, weighted.abi, weighted.cpl_variation_front,
                weighted.cpl_variation_rear), strict=True)}}
    return withhold_incomplete(IndexResult(
        road_holding=holding, **lap_values,
        car=vd.car, track=track.name, speed_min=lo, speed_max=hi,
        road_class=cls, pmi=pmi, abi=abi, pmi_half_step=pmi_h, abi_half_step=abi_h,
        pmi_partial=pmi, abi_partial=abi, complete=not excluded,
        coverage=(n_range - len(excluded)) / n_range if n_range else 0.0,
        speed=v[sel], pitch_moment_var=np.where(valid[sel], pm[sel], np.nan),
        aerobalance_var=np.where(valid[sel], ab[sel], np.nan),
        unstable_speeds=v[sel & vd.unstable], floor_contact_speeds=v[sel & vd.floor_contact],
        excluded_speeds=excluded, step=step, damping_crossings=crossings,
        grid_dependent=bool(abs(rel) > GRID_DEPENDENCE_LIMIT or len(crossings) > 0),
        half_step_change=rel,
    ))


def _finite_or_none(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def _positions(speed: FloatArray, wanted: FloatArray, track: Track) -> NDArray[np.intp]:
    """Positions of ``wanted`` speeds among the increasing analysis ``speed``s. [m/s]"""
    tol = 1e-9 * max(1.0, float(np.max(wanted, initial=1.0)))
    pos = np.clip(np.searchsorted(speed, wanted - tol), 0, max(speed.size - 1, 0))
    bad = np.abs(speed[pos] - wanted) >= tol if speed.size else np.ones(wanted.size, bool)
    if np.any(bad):
        kmh = ", ".join(f"{x * 3.6:g}" for x in wanted[bad][:5])
        raise ValueError(f"track {track.name!r}: the logged lap's speeds {kmh} km/h are not "
                         "among the analysis speeds; include the track in variance_density")
    return pos


def normalise(result: IndexResult, baseline: IndexResult) -> IndexResult:
    """``result`` with ``pmi_normalised = PMI / PMI_baseline`` (and ABI, the road-holding
    metrics and, with a logged lap, the time-weighted indices).

    The ratios are None when either index is incomplete (or the baseline's is zero);
    ``grid_dependent`` is also true when the baseline's index is grid-dependent.
    """
    def ratio(x: float | None, y: float | None) -> float | None:
        if x is None or y is None or not (np.isfinite(x) and np.isfinite(y)) or y == 0:
            return None
        return x / y

    holding = None
    if result.road_holding is not None and baseline.road_holding is not None:
        holding = normalised_metrics(result.road_holding, baseline.road_holding)
    lap: dict[str, Any] = {f"{k}_normalised": ratio(getattr(result, k), getattr(baseline, k))
                           for k in TIME_WEIGHTED}
    return withhold_incomplete(replace(
        result, **lap, pmi_normalised=ratio(result.pmi, baseline.pmi),
        abi_normalised=ratio(result.abi, baseline.abi),
        grid_dependent=result.grid_dependent or baseline.grid_dependent,
        baseline_grid_dependent=baseline.grid_dependent, road_holding_normalised=holding))


def pmi(car: Car, track: Track, settings: Settings, baseline: Car | None = None
        ) -> IndexResult:
    """Pitch moment index of a car on a track, normalised to ``baseline`` if given.

    The index alone, from one unchunked :func:`variance_density`; ``aeroride pmi`` and
    :func:`aeroride_cli.api.pmi` run :func:`aeroride_cli.single.pmi_run` (chunked
    density, checks, warnings), whose numbers can differ from these in the last bits.
    """
    road = settings.road_class
    res = index_from_density(variance_density(car, settings, (track,)), track, road)
    if baseline is not None:
        base = index_from_density(variance_density(baseline, settings, (track,)), track, road)
        res = normalise(res, base)
    return res


__all__ = ["OUTPUTS", "INDEX_OUTPUTS", "analysis_speeds", "trim_sweep", "modes", "ModesResult",
           "response", "FrequencyResponse", "variance_density", "VarianceDensity",
           "variance_density_at", "concat_densities", "index_from_density", "IndexResult",
           "normalise", "pmi", "on_grid", "COMPARABLE_FIELDS", "EXCLUSION_REASONS",
           "excluded_ranges", "excluded_text", "exclusion_reasons", "withhold_incomplete",
           "TimeWeighted", "time_weighted_index", "TIME_WEIGHTED", "trace_speeds",
           "ROAD_HOLDING_OUTPUTS",
           "RoadHolding", "METRICS"]
