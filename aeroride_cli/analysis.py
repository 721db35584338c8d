"""Library entry points: trim sweep, modes, frequency response and the index for one
setup. Pure functions of SI dataclasses; no files, tables or plots here.

The work of a setup is done once over the whole speed grid
(:func:`variance_density`) and integrated for each track afterwards
(:func:`index_from_density`), so a sweep over several circuits trims, linearises
and integrates each car once.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from aeroride_cli.model.car import Car, Settings, Track, speed_grid
from aeroride_cli.model.index import damping_crossings, on_grid, range_selection, speed_index
from aeroride_cli.model.linearise import OUTPUTS, LinearModel, linearize
from aeroride_cli.model.metrics import METRICS, RoadHolding, mean_tyre_loads, road_holding
from aeroride_cli.model.metrics import normalised as normalised_metrics
from aeroride_cli.model.modes import Modes, eigen, modal_analysis, unstable_ranges
from aeroride_cli.model.response import frequency_response, modal_form
from aeroride_cli.model.response import variance_density as _variance_density
from aeroride_cli.model.road import road_class_gd0
from aeroride_cli.model.trim import TrimResult, find_operating_point

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Outputs whose variance density is integrated into an index.
INDEX_OUTPUTS = ("pitch_moment", "aerobalance")
#: Outputs of the road-holding and clearance metrics (model-spec section 9), evaluated
#: in the same frequency integral as the index outputs.
ROAD_HOLDING_OUTPUTS = ("tyre_load_front", "tyre_load_rear", "ride_height_front",
                        "ride_height_rear")

#: Relative PMI change between the step and the half step above which the index is
#: reported as grid-dependent.
GRID_DEPENDENCE_LIMIT = 0.01

#: Names of the per-speed computation failures, as every output writes them.
NOT_CONVERGED = "trim not converged"
FLOOR_CONTACT = "floor contact"
BUMP_STOP_SOFTENING = "bump stop past its monotonic range"
UNSTABLE = "unstable"
NON_FINITE = "non-finite result"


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
    for t in tracks:
        ends += [t.speed_min, t.speed_max]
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
        speeds = speeds[keep]
    return speeds


def trim_sweep(car: Car, settings: Settings, tracks: tuple[Track, ...] = ()) -> TrimResult:
    """Quasi-static trim over the analysis grid (paper Fig. 4-5)."""
    return find_operating_point(car, analysis_speeds(settings, tracks))


@dataclass(frozen=True)
class ModesResult:
    """Trim, linear models and modes over the analysis grid."""

    trim: TrimResult
    model: LinearModel
    modes: Modes


def modes(car: Car, settings: Settings, tracks: tuple[Track, ...] = ()) -> ModesResult:
    """Natural frequencies, damping ratios and names of the modes (paper Fig. 7-8)."""
    trim = trim_sweep(car, settings, tracks)
    model = linearize(car, trim)
    return ModesResult(trim, model, modal_analysis(model, car.a, car.b))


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
    step : the analysis step. [m/s]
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
    step: float
    trim: TrimResult = field(repr=False)


def variance_density(car: Car, settings: Settings, tracks: tuple[Track, ...] = (),
                     full_grid: bool = False) -> VarianceDensity:
    """Trim, linearise and integrate over frequency, once for a car (model-spec section 6).

    The speeds are those the tracks' indices need (grid speeds inside each range,
    the range ends, and the half-step speeds inside the ranges); with
    ``full_grid`` (or no track) the whole 0-``max_speed`` grid as well, for plots.
    """
    speeds = analysis_speeds(settings, tracks, half_step=True, full_grid=full_grid)
    return variance_density_at(car, settings, speeds)


def variance_density_at(car: Car, settings: Settings, speeds: FloatArray) -> VarianceDensity:
    """:func:`variance_density` at given increasing speeds [m/s] (a chunk of the grid).

    Every speed is trimmed independently (continuation in dynamic pressure), so the
    result at a speed does not depend on which other speeds are in the chunk.
    """
    trim = find_operating_point(car, speeds)
    full = linearize(car, trim)
    eig = eigen(full.A)
    modes_ = modal_analysis(full, car.a, car.b, eig)
    model = full.select(INDEX_OUTPUTS + ROAD_HOLDING_OUTPUTS)
    form = modal_form(model, eig)
    var = _variance_density(model, 1.0, settings.band, settings.refine, form)
    finite = np.all(np.isfinite(var), axis=1)
    valid = trim.valid & finite
    load_f, load_r = mean_tyre_loads(car, trim.downforce, trim.pitch_moment)
    return VarianceDensity(
        tyre_load_front=var[:, 2], tyre_load_rear=var[:, 3], ride_height_front=var[:, 4],
        ride_height_rear=var[:, 5], tyre_load_mean_front=load_f, tyre_load_mean_rear=load_r,
        car=car.name, speed=np.asarray(speeds, dtype=float), pitch_moment=var[:, 0],
        aerobalance=var[:, 1], converged=trim.converged, floor_contact=trim.floor_contact,
        bump_stop_softening=trim.bump_stop_softening, unstable=modes_.any_unstable,
        damping_ratio=modes_.damping_ratio, valid=valid, step=settings.speed_step, trim=trim)


def concat_densities(parts: list[VarianceDensity]) -> VarianceDensity:
    """Join the densities of consecutive speed chunks of one car."""
    first = parts[0]
    arrays = {}
    for name in ("speed", "pitch_moment", "aerobalance", "converged", "floor_contact",
                 "bump_stop_softening", "unstable", "damping_ratio", "valid",
                 "tyre_load_front", "tyre_load_rear", "ride_height_front", "ride_height_rear",
                 "tyre_load_mean_front", "tyre_load_mean_rear"):
        arrays[name] = np.concatenate([getattr(p, name) for p in parts])
    trim = TrimResult(**{k: np.concatenate([getattr(p.trim, k) for p in parts])
                         for k in TrimResult.__dataclass_fields__})
    return VarianceDensity(car=first.car, step=first.step, trim=trim, **arrays)


@dataclass(frozen=True)
class IndexResult:
    """PMI and ABI of one car on one track.

    Attributes
    ----------
    pmi : [N^2 m^2 m/s];  abi : [m/s];  the ``*_half_step`` ones at half the step.
    speed, pitch_moment_var, aerobalance_var : the density used (grid speeds in range).
        [m/s, N^2 m^2, -]
    unstable_speeds, floor_contact_speeds : in range, on the grid. [m/s]
    excluded_speeds : in range, left out of the index, with a reason each. [m/s]
    grid_dependent : the index changes by more than 1 % at half the step, or a
        damping ratio crosses zero in range.
    damping_crossings : speeds in range where a damping ratio changes sign. [m/s]
    road_holding : tyre-load, ride-height, clearance and damping metrics of the range
        (model-spec section 9); its scalars are None when a speed is excluded.
    road_holding_normalised : ``{metric}_normalised`` ratios to a baseline (with
        :func:`normalise`).
    """

    car: str
    track: str
    speed_min: float
    speed_max: float
    road_class: str
    pmi: float
    abi: float
    pmi_half_step: float
    abi_half_step: float
    speed: FloatArray
    pitch_moment_var: FloatArray
    aerobalance_var: FloatArray
    unstable_speeds: FloatArray
    floor_contact_speeds: FloatArray
    excluded_speeds: tuple[tuple[float, str], ...]
    damping_crossings: tuple[float, ...]
    grid_dependent: bool
    pmi_normalised: float | None = None
    abi_normalised: float | None = None
    road_holding: RoadHolding | None = None
    road_holding_normalised: dict[str, float | None] | None = None

    def metric(self, name: str) -> float | None:
        """An index or metric by name: ``pmi``, ``abi``, a road-holding metric
        (:data:`aeroride_cli.model.metrics.METRICS`, SI) or its ``*_normalised`` ratio.
        None when undefined."""
        if name in ("pmi", "abi"):
            x = float(getattr(self, name))
            return x if np.isfinite(x) else None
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
        """Human-readable warnings about this index."""
        out = []
        if self.grid_dependent:
            rel = (self.pmi_half_step / self.pmi - 1) * 100 if self.pmi else float("nan")
            msg = (f"index is grid-dependent: PMI changes by {rel:+.1f} % at half the speed "
                   "step")
            if self.damping_crossings:
                kmh = ", ".join(f"{v * 3.6:.1f}" for v in self.damping_crossings)
                msg += f"; a damping ratio crosses zero at {kmh} km/h"
            out.append(msg)
        if self.excluded_speeds:
            out.append(f"{len(self.excluded_speeds)} speed(s) excluded from the index: "
                       + excluded_text(self.speed, self.excluded_speeds))
        return out


def excluded_text(speed: FloatArray, excluded: tuple[tuple[float, str], ...]) -> str:
    """``"floor contact at 200-216 km/h; trim not converged at 180 km/h"``.

    Parameters
    ----------
    speed : numpy.ndarray
        The speeds the excluded ones are among (:attr:`IndexResult.speed`), for
        contiguous ranges. [m/s]
    excluded : tuple of (speed [m/s], reason)
        As :attr:`IndexResult.excluded_speeds`.
    """
    v = np.asarray(speed, dtype=float)
    parts = []
    for reason in dict.fromkeys(r for _, r in excluded):
        mask = np.zeros(v.size, dtype=bool)
        for x, r in excluded:
            if r == reason:
                mask |= np.abs(v - x) < 1e-9
        ranges = [f"{lo * 3.6:.12g}" if hi == lo else f"{lo * 3.6:.12g}-{hi * 3.6:.12g}"
                  for lo, hi in unstable_ranges(v, mask)]
        parts.append(f"{reason} at {', '.join(ranges)} km/h")
    return "; ".join(parts)


def _reason(vd: VarianceDensity, i: int) -> str:
    """Why speed ``i`` is not valid: the first of the failures that holds."""
    if not vd.converged[i]:
        return NOT_CONVERGED
    if vd.floor_contact[i]:
        return FLOOR_CONTACT
    if vd.bump_stop_softening[i]:
        return BUMP_STOP_SOFTENING
    return NON_FINITE


def index_from_density(vd: VarianceDensity, track: Track, road_class: str | None = None
                       ) -> IndexResult:
    """Integrate a car's variance density over a track's speed range.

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
        When the track's range ends are not among the analysis speeds.
    """
    cls = (road_class or track.road_class).upper()
    gd0 = road_class_gd0(cls)
    v = vd.speed
    for end in (track.speed_min, track.speed_max):
        if not np.any(np.abs(v - end) < 1e-9):
            raise ValueError(f"track {track.name!r}: speed {end * 3.6:g} km/h is not among "
                             "the analysis speeds; include the track in variance_density")
    pm = vd.pitch_moment * gd0
    ab = vd.aerobalance * gd0
    step = vd.step
    pmi, used = speed_index(v, pm, vd.valid, step, track.speed_min, track.speed_max)
    abi, _ = speed_index(v, ab, vd.valid, step, track.speed_min, track.speed_max)
    pmi_h, _ = speed_index(v, pm, vd.valid, step / 2, track.speed_min, track.speed_max)
    abi_h, _ = speed_index(v, ab, vd.valid, step / 2, track.speed_min, track.speed_max)
    sel = range_selection(v, step, track.speed_min, track.speed_max)
    sel_half = range_selection(v, step / 2, track.speed_min, track.speed_max)
    excluded = tuple((float(v[i]), _reason(vd, int(i))) for i in np.flatnonzero(sel & ~vd.valid))
    crossings = tuple(damping_crossings(v[sel_half], vd.damping_ratio[sel_half],
                                        track.speed_min, track.speed_max))
    rel = abs(pmi_h / pmi - 1) if np.isfinite(pmi) and pmi > 0 else 0.0
    trim = vd.trim
    holding = road_holding(
        v, vd.valid, step, track.speed_min, track.speed_max,
        tyre_load_var=(vd.tyre_load_front * gd0, vd.tyre_load_rear * gd0),
        ride_height_var=(vd.ride_height_front * gd0, vd.ride_height_rear * gd0),
        tyre_load_mean=(vd.tyre_load_mean_front, vd.tyre_load_mean_rear),
        ride_height=(trim.ride_height_front, trim.ride_height_rear),
        damping_ratio=vd.damping_ratio)
    return IndexResult(
        road_holding=holding,
        car=vd.car, track=track.name, speed_min=track.speed_min, speed_max=track.speed_max,
        road_class=cls, pmi=pmi, abi=abi, pmi_half_step=pmi_h, abi_half_step=abi_h,
        speed=v[sel], pitch_moment_var=np.where(vd.valid[sel], pm[sel], np.nan),
        aerobalance_var=np.where(vd.valid[sel], ab[sel], np.nan),
        unstable_speeds=v[sel & vd.unstable], floor_contact_speeds=v[sel & vd.floor_contact],
        excluded_speeds=excluded, damping_crossings=crossings,
        grid_dependent=bool(rel > GRID_DEPENDENCE_LIMIT or len(crossings) > 0),
    )


def normalise(result: IndexResult, baseline: IndexResult) -> IndexResult:
    """``result`` with ``pmi_normalised = PMI / PMI_baseline`` (and ABI)."""
    from dataclasses import replace

    def ratio(x: float, y: float) -> float:
        return x / y if np.isfinite(x) and np.isfinite(y) and y != 0 else float("nan")

    holding = None
    if result.road_holding is not None and baseline.road_holding is not None:
        holding = normalised_metrics(result.road_holding, baseline.road_holding)
    return replace(result, pmi_normalised=ratio(result.pmi, baseline.pmi),
                   abi_normalised=ratio(result.abi, baseline.abi),
                   road_holding_normalised=holding)


def pmi(car: Car, track: Track, settings: Settings, baseline: Car | None = None
        ) -> IndexResult:
    """Pitch moment index of a car on a track, normalised to ``baseline`` if given."""
    road = settings.road_class
    res = index_from_density(variance_density(car, settings, (track,)), track, road)
    if baseline is not None:
        base = index_from_density(variance_density(baseline, settings, (track,)), track, road)
        res = normalise(res, base)
    return res


__all__ = ["OUTPUTS", "INDEX_OUTPUTS", "analysis_speeds", "trim_sweep", "modes", "ModesResult",
           "response", "FrequencyResponse", "variance_density", "VarianceDensity",
           "variance_density_at", "concat_densities", "index_from_density", "IndexResult",
           "normalise", "pmi", "on_grid", "ROAD_HOLDING_OUTPUTS", "RoadHolding", "METRICS"]
