"""Road-holding, clearance and damping metrics in the JSON documents and tables.

The metrics themselves are computed in :mod:`aeroride_cli.model.metrics`; this module
turns them into edge units (mm, km/h) and the keys every output uses:

``cpli_front``, ``cpli_rear`` [N^2 m/s], ``cpl_variation_front``,
``cpl_variation_rear`` [fraction], ``ride_height_rms_front``, ``ride_height_rms_rear``
[mm], ``min_clearance_front``, ``min_clearance_rear`` [mm], ``min_damping_ratio`` [-],
``min_damping_speed_kmh``; with a baseline each metric's ``*_normalised`` ratio.
Sweep and batch rows also carry the lap-time-weighted indices :data:`TIME_WEIGHTED_KEYS`
(``pmi_time_weighted`` [N^2 m^2], ``abi_time_weighted`` [-],
``cpl_variation_front_time_weighted``, ``cpl_variation_rear_time_weighted``
[fraction]) and their ratios, null on a track without a logged lap.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from aeroride_cli.model.metrics import HIGHER_IS_BETTER, METRICS
from aeroride_cli.units import KMH, MM

if TYPE_CHECKING:
    from aeroride_cli.analysis import IndexResult, VarianceDensity


#: Metrics reported in millimetres at the edge.
MM_METRICS = frozenset({"ride_height_rms_front", "ride_height_rms_rear",
                        "min_clearance_front", "min_clearance_rear"})
#: Every key :func:`metric_keys` gives, in order (without the normalised ones).
KEYS: tuple[str, ...] = (*METRICS[:-1], "min_damping_ratio", "min_damping_speed_kmh")
#: The lap-time-weighted indices (SI values are the edge values: N^2 m^2, -, fractions).
TIME_WEIGHTED_KEYS: tuple[str, ...] = (
    "pmi_time_weighted", "abi_time_weighted", "cpl_variation_front_time_weighted",
    "cpl_variation_rear_time_weighted")
#: Columns of the time-weighted indices in sweep and batch rows: each, then its ratio.
TIME_WEIGHTED_COLUMNS: tuple[str, ...] = tuple(
    c for k in TIME_WEIGHTED_KEYS for c in (k, f"{k}_normalised"))
#: Keys a ranking or a gate may name: the indices, the metrics and their ratios.
RANKABLE: tuple[str, ...] = (
    "pmi", "pmi_normalised", "abi", "abi_normalised", *METRICS,
    *(f"{m}_normalised" for m in METRICS), *TIME_WEIGHTED_COLUMNS)
#: Per-speed columns added to ``variance_density`` rows and the density CSV.
DENSITY_KEYS: tuple[str, ...] = ("tyre_load_front_var", "tyre_load_rear_var",
                                 "ride_height_front_var", "ride_height_rear_var")


def edge_value(name: str, value: float | None) -> float | None:
    """A metric (SI) in its edge unit: mm for ride heights and clearances."""
    if value is None or not math.isfinite(value):
        return None
    return float(value * MM) if name in MM_METRICS else float(value)


def higher_is_better(name: str) -> bool:
    """Whether a larger value of a rankable key is better (clearance, damping)."""
    base = name[:-len("_normalised")] if name.endswith("_normalised") else name
    return base in HIGHER_IS_BETTER


def metric_keys(index: IndexResult, normalised: bool) -> dict[str, Any]:
    """The metric keys of one index, edge units; None where undefined."""
    rh = index.road_holding
    out: dict[str, Any] = {}
    for name in METRICS:
        out[name] = edge_value(name, None if rh is None else rh.metric(name))
    speed = None if rh is None else rh.min_damping_speed
    out["min_damping_speed_kmh"] = None if speed is None else float(f"{speed * KMH:.12g}")
    if normalised:
        ratios = index.road_holding_normalised or {}
        for name in METRICS:
            out[f"{name}_normalised"] = ratios.get(f"{name}_normalised")
    return out


def density_columns(index: IndexResult) -> dict[str, np.ndarray]:
    """Per-speed variances of the range's speeds (those of ``variance_density`` rows):
    tyre loads [N^2], ride heights [mm^2]; NaN where excluded."""
    rh = index.road_holding
    n = index.speed.size
    if rh is None:
        return {k: np.full(n, np.nan) for k in DENSITY_KEYS}
    return {"tyre_load_front_var": rh.tyre_load_front_var,
            "tyre_load_rear_var": rh.tyre_load_rear_var,
            "ride_height_front_var": rh.ride_height_front_var * MM**2,
            "ride_height_rear_var": rh.ride_height_rear_var * MM**2}


def add_to_pmi_doc(doc: dict[str, Any], index: IndexResult, normalised: bool) -> None:
    """Add the metric keys and the per-speed variances to an ``aeroride pmi`` document
    (before :func:`aeroride_cli.report.tables.json_safe`)."""
    doc.update(metric_keys(index, normalised))
    cols = density_columns(index)
    for i, row in enumerate(doc.get("variance_density", [])):
        for k in DENSITY_KEYS:
            x = float(cols[k][i])
            row[k] = x if math.isfinite(x) else None


def density_table_columns(vd: VarianceDensity, gd0: float, valid: np.ndarray
                          ) -> dict[str, np.ndarray]:
    """Per-speed variances at every analysis speed for ``pmi_variance_density.csv``:
    tyre loads [N^2], ride heights [mm^2]; NaN where not valid."""
    return {
        "tyre_load_front_var": np.where(valid, vd.tyre_load_front * gd0, np.nan),
        "tyre_load_rear_var": np.where(valid, vd.tyre_load_rear * gd0, np.nan),
        "ride_height_front_var": np.where(valid, vd.ride_height_front * gd0 * MM**2, np.nan),
        "ride_height_rear_var": np.where(valid, vd.ride_height_rear * gd0 * MM**2, np.nan),
    }


def summary_columns(doc: Mapping[str, Any]) -> dict[str, Any]:
    """The metric columns of the one-row ``aeroride pmi --format csv`` summary."""
    keys = [*KEYS, *(f"{m}_normalised" for m in METRICS)]
    return {k: (np.nan if doc[k] is None else doc[k]) for k in keys if k in doc}


def summary_lines(doc: Mapping[str, Any]) -> list[tuple[str, str]]:
    """``(label, value)`` lines of the metrics for the ``aeroride pmi`` table."""
    def num(x: Any, unit: str = "", pct: bool = False) -> str:
        if x is None:
            return "n/a"
        return f"{x * 100:.3g} %" if pct else f"{x:.6g}{unit}"

    def ratio(key: str) -> str:
        r = doc.get(f"{key}_normalised", "absent")
        if r == "absent":
            return ""
        return f"  (x{r:.4g} baseline)" if r is not None else "  (baseline ratio n/a)"

    speed = doc.get("min_damping_speed_kmh")
    at = f" at {speed:g} km/h" if speed is not None else ""
    return [
        ("CPLI front / rear", f"{num(doc['cpli_front'], ' N^2 m/s')}{ratio('cpli_front')} / "
                              f"{num(doc['cpli_rear'], ' N^2 m/s')}{ratio('cpli_rear')}"),
        ("CPL variation front / rear",
         f"{num(doc['cpl_variation_front'], pct=True)}{ratio('cpl_variation_front')} / "
         f"{num(doc['cpl_variation_rear'], pct=True)}{ratio('cpl_variation_rear')}"),
        ("ride-height RMS front / rear",
         f"{num(doc['ride_height_rms_front'], ' mm')}{ratio('ride_height_rms_front')} / "
         f"{num(doc['ride_height_rms_rear'], ' mm')}{ratio('ride_height_rms_rear')}"),
        ("min clearance front / rear",
         f"{num(doc['min_clearance_front'], ' mm')} / {num(doc['min_clearance_rear'], ' mm')}"
         " (ride height - 3 sigma)"),
        ("least damping ratio", f"{num(doc['min_damping_ratio'])}{at}"),
    ]


def time_weighted_keys(index: IndexResult) -> dict[str, Any]:
    """The columns :data:`TIME_WEIGHTED_COLUMNS` of one normalised index; None without a
    logged lap, when the index is incomplete or (ratios) the baseline's is undefined."""
    return {k: index.metric(k) for k in TIME_WEIGHTED_COLUMNS}


def record_keys(index: IndexResult) -> dict[str, Any]:
    """The metric columns of a sweep, batch or optimise row (every row is normalised):
    :data:`TIME_WEIGHTED_COLUMNS`, then the road-holding metrics and their ratios."""
    return {**time_weighted_keys(index), **metric_keys(index, normalised=True)}


def rank_value(record: Mapping[str, Any], key: str) -> float | None:
    """A row's value of a rankable key, oriented so that smaller is better; None when
    undefined."""
    x = record.get(key)
    if x is None or not isinstance(x, (int, float)) or not math.isfinite(x):
        return None
    return -float(x) if higher_is_better(key) else float(x)


def add_ranks(records: list[dict[str, Any]], key: str, by: tuple[str, ...] = ("track",)
              ) -> None:
    """Set ``rank`` of every record: 1 = best by ``key`` within each group of equal
    ``by`` values (the track, and the case of a batch); None where ``key`` is undefined."""
    groups: dict[tuple[Any, ...], list[tuple[float, int]]] = {}
    for i, r in enumerate(records):
        r["rank"] = None
        v = rank_value(r, key)
        if v is not None:
            groups.setdefault(tuple(r.get(b) for b in by), []).append((v, i))
    for members in groups.values():
        members.sort()
        for pos, (_, i) in enumerate(members, start=1):
            records[i]["rank"] = pos
