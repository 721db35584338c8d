"""Reproduction of the paper's published behaviour: markers and figures.

The paper's Formula 3 car (Marchesin et al., *High downforce race car vertical dynamics:
aerodynamic index*, Vehicle System Dynamics 2017) is confidential, but the paper
publishes how it behaves (``docs/paper-reproduction.md``). This module

- evaluates those published observations ("markers") on a car, returning a
  :class:`MarkerResult` with the paper's value, ours, the tolerance and pass/fail;
- builds the paper's Fig. 12 setup variants from a baseline setup;
- runs everything the paper's figures need once (:func:`run_paper`); the figures
  (4, 5, 6, 7, 8, 10, 11, 12, 13 and 14, files :data:`FIGURES`) and the marker tables
  are written by :func:`aeroride_cli.report.paper_plots.write_paper`.

Library layer: SI inside, engineering units (mm, km/h, Hz) only in the marker values
and tables. No matplotlib.

Markers whose paper values cannot all be met by one plausible car (see
``docs/paper-reproduction.md``) carry a ``conflict`` note in :data:`MARKERS`; the
values we reach for them are documented there and pinned in ``tests/test_paper.py``.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from aeroride_cli.analysis import (
    IndexResult,
    ModesResult,
    VarianceDensity,
    index_from_density,
    modes,
    normalise,
    variance_density,
)
from aeroride_cli.model.aero import coefficients
from aeroride_cli.model.car import Car, Settings, Track
from aeroride_cli.sweep import (
    CM_SCALE,
    PAPER_CM_FACTORS,
    PAPER_OFFSET,
    PAPER_REAR_RIDE_HEIGHT,
    SOFT_STIFF,
    apply_changes,
    param_value,
    resolve_param,
    soft_stiff_changes,
)
from aeroride_cli.units import KMH, MM, clean

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "FIGURES",
    "MARKERS",
    "PAPER_TRACKS",
    "VARIANTS",
    "Marker",
    "MarkerResult",
    "MarkerSpec",
    "PaperRun",
    "VariantSpec",
    "evaluate_markers",
    "load_variants",
    "modal_markers",
    "paper_settings",
    "paper_tracks",
    "quasi_static_markers",
    "run_paper",
    "variance_drop",
    "variant_setup",
    "variant_setups",
]

FloatArray = NDArray[np.float64]

#: Circuits of the paper's Fig. 14 (bundled track names).
PAPER_TRACKS: tuple[str, ...] = ("circuit1", "circuit2")
#: Top speed of the paper's quasi-static sweep (Fig. 4). [km/h]
TOP_SPEED_KMH = 230.0
#: Speed of the paper's rear bump-stop entry observation (Fig. 4). [km/h]
BUMP_ENTRY_SPEED_KMH = 100.0
#: Speed range of the paper's Figs. 6 and 7 frequency statements. [km/h]
MODE_RANGE_KMH = (70.0, 230.0)
#: "Near 150 km/h": the stall-speed window (150 +/- 15 km/h) in which a sudden drop of
#: the pitch-moment variance density is looked for. [km/h]
DROP_WINDOW_KMH = (135.0, 165.0)
#: A fall of the variance density by at least this fraction, inside the window, from a
#: value at a lower speed of the window, is a "sudden drop".
DROP_THRESHOLD = 0.10


def paper_settings() -> Settings:
    """The paper's analysis settings: 0-235 km/h in 2.5 km/h steps, 0.1-60 Hz."""
    return Settings(speed_step=2.5 / KMH, max_speed=235.0 / KMH, band=(0.1, 60.0))


def paper_tracks() -> tuple[Track, ...]:
    """The bundled circuits 1 and 2 (paper Table 1), used in Fig. 14."""
    from aeroride_cli.io import load_track

    return tuple(load_track(name) for name in PAPER_TRACKS)


# ---------------------------------------------------------------------------------------
# Fig. 12 variants


@dataclass(frozen=True)
class VariantSpec:
    """One of the paper's Fig. 12 setup variants: one entry of ``sweep --preset paper``.

    Attributes
    ----------
    key : str
        File stem under ``setups/paper/`` and key of :attr:`PaperRun.densities`.
    label : str
        Legend text.
    group : str
        Fig. 12 panel (and Fig. 13 column for ride heights and gaps).
    param : str
        The sweep parameter (alias) it changes, or
        :data:`aeroride_cli.sweep.SOFT_STIFF` (springs and tyres together).
    value : callable
        The parameter's value (file units) from its baseline value; unused for
        :data:`~aeroride_cli.sweep.SOFT_STIFF`.
    """

    key: str
    label: str
    group: str
    param: str
    value: Callable[[float], float]


def _plus_offset(base: float) -> float:
    return clean(base + PAPER_OFFSET)


def _factor(k: float) -> Callable[[float], float]:
    return lambda _: k


#: The paper's Fig. 12 variants (the first two also drive the Fig. 14 markers): the
#: ``--preset paper`` entries the paper draws (:func:`aeroride_cli.sweep.preset_variants`).
VARIANTS: tuple[VariantSpec, ...] = (
    VariantSpec("front-ride-height-plus", "front ride height +2 mm", "ride height",
                "front_ride_height", _plus_offset),
    VariantSpec("rear-ride-height-38", "rear ride height 38 mm", "ride height",
                "rear_ride_height", lambda _: PAPER_REAR_RIDE_HEIGHT),
    VariantSpec("front-gap-plus", "front gap +2 mm", "bump-stop gap", "front_gap",
                _plus_offset),
    VariantSpec("rear-gap-plus", "rear gap +2 mm", "bump-stop gap", "rear_gap", _plus_offset),
    VariantSpec("cm-minus-2pct", "$C_m$ -2 %", "centre of pressure", CM_SCALE,
                _factor(PAPER_CM_FACTORS[0])),
    VariantSpec("cm-plus-2pct", "$C_m$ +2 %", "centre of pressure", CM_SCALE,
                _factor(PAPER_CM_FACTORS[1])),
    VariantSpec("soft-suspension-stiff-tyre", "springs x0.8, tyres x1.2",
                "soft suspension, stiffer tyre", SOFT_STIFF, _factor(1.0)),
)
_VARIANT_BY_KEY = {v.key: v for v in VARIANTS}


def variant_setup(setup: Mapping[str, Any], key: str) -> dict[str, Any]:
    """A Fig. 12 variant of a setup mapping (file units).

    Parameters
    ----------
    setup : mapping
        The baseline setup (the documented keys, file units).
    key : str
        A :data:`VARIANTS` key.

    Returns
    -------
    dict
        A changed deep copy, named ``"<name> [<label>]"``.
    """
    spec = _VARIANT_BY_KEY[key]
    if spec.param == SOFT_STIFF:
        changes = soft_stiff_changes(setup)
    else:
        p = resolve_param(spec.param, setup)
        changes = ((p, spec.value(param_value(setup, p))),)
    data = apply_changes(setup, changes)
    if spec.param == CM_SCALE:  # the scaled coefficients without float noise
        aero = data["aero"]
        name = "cm" if aero.get("cm") is not None else "ab"
        aero[name] = {k: clean(float(v)) for k, v in aero[name].items()}
    data["name"] = f"{setup.get('name', 'car')} [{spec.label.replace('$', '')}]"
    return data


def variant_setups(setup: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Every Fig. 12 variant of a setup mapping, by key (see :func:`variant_setup`)."""
    return {v.key: variant_setup(setup, v.key) for v in VARIANTS}


def variants_dir() -> Path:
    """Directory of the bundled Fig. 12 variant setups (``setups/paper``)."""
    from aeroride_cli.io import bundled_setups_dir

    return bundled_setups_dir() / "paper"


def load_variants(directory: str | Path | None = None) -> dict[str, Car]:
    """Load the Fig. 12 variant setups (``setups/paper/<key>.yaml``).

    Parameters
    ----------
    directory : path, optional
        Defaults to the bundled ``setups/paper``.

    Raises
    ------
    InputError
        When a variant file is missing or invalid.
    """
    from aeroride_cli.errors import InputError
    from aeroride_cli.io import load_setup

    base = Path(directory) if directory is not None else variants_dir()
    out = {}
    for v in VARIANTS:
        path = base / f"{v.key}.yaml"
        if not path.is_file():
            raise InputError(f"missing Fig. 12 variant setup {path} (run "
                             "scripts/calibrate_f3.py --write to regenerate)")
        out[v.key] = load_setup(path)
    return out


# ---------------------------------------------------------------------------------------
# markers


@dataclass(frozen=True)
class MarkerSpec:
    """A published observation of the paper's car.

    Attributes
    ----------
    key : str
    description : str
    paper : str
        The paper's value as text.
    target : float or None
        Numeric target (None for sign/shape markers).
    tolerance : float or None
        Half-width of the accepted band around ``target`` (0: exact).
    unit : str
    kind : {'value', 'sign', 'shape'}
    figure : str
        Where the paper shows it.
    conflict : str or None
        Why the calibrated car does not meet it (documented conflict), if so.
    """

    key: str
    description: str
    paper: str
    target: float | None
    tolerance: float | None
    unit: str
    kind: str
    figure: str
    conflict: str | None = None

    @property
    def tolerance_text(self) -> str:
        """The tolerance as table text."""
        if self.kind == "sign":
            return "sign"
        if self.kind == "shape":
            return "shape"
        if not self.tolerance:
            return "exact"
        return f"+/- {self.tolerance:g} {self.unit}".rstrip()


_CONFLICT_FREQ = ("reachable within the bounds (a search forcing it gets 7.29 Hz), but the "
                  "stiffer rear then travels less than the paper's Fig. 4 and four trim "
                  "and mode markers go (docs/paper-reproduction.md, conflict 1)")
_CONFLICT_REAR_70 = ("reachable within the bounds (a search forcing it gets 6.19 Hz), but only "
                     "by giving up the rear tyre deflection at 100 km/h and four more trim "
                     "and mode markers (docs/paper-reproduction.md, conflict 1)")
_CONFLICT_NAMES = ("the front is the stiffer end at low speed, so the two sprung modes swap "
                   "names near 75 and 125 km/h; a front softer than the rear at low "
                   "speed loses front trim markers (conflict 1)")
_CONFLICT_ONSET = ("a front-end bounce that turns unstable inside circuits 1 and 2 (56-224 "
                   "km/h) makes every Fig. 14 ratio grid-dependent; the fit keeps it stable "
                   "to 235 km/h instead (conflict 6)")
_CONFLICT_TYRE = ("18 mm of rear tyre deflection with a stall near 20 mm needs more "
                  "downforce than an F3 car has; a search forcing it loses the stall "
                  "(conflict 1)")
_CONFLICT_RIDE_100 = ("24 mm at 100 km/h and the stall near 150 km/h at about 20 mm need the "
                      "rear to drop only 4 mm between 100 and 150 km/h while its tyre alone "
                      "takes more (conflict 4)")
_CONFLICT_38 = ("a 2 mm higher static rear ride height cannot keep above the stall height a "
                "rear axle that moves about 30 mm by 230 km/h (conflict 2)")
_CONFLICT_PMI = ("the 38 mm car is louder than the baseline below its later stall, and "
                 "circuit 1 weights those speeds (conflict 3)")

#: Every marker of the reproduction table, in table order.
MARKERS: tuple[MarkerSpec, ...] = (
    MarkerSpec("front_gap", "front bump-stop gap", "0 mm", 0.0, 0.0, "mm", "value", "Fig. 4"),
    MarkerSpec("rear_gap", "rear bump-stop gap", "6 mm", 6.0, 0.0, "mm", "value", "Fig. 4"),
    MarkerSpec("rear_ride_height_100", "rear ride height at 100 km/h",
               "24 mm (12 mm below 36 mm static)", 24.0, 2.0, "mm", "value", "Fig. 4",
               _CONFLICT_RIDE_100),
    MarkerSpec("rear_tyre_deflection_100", "rear tyre deflection at 100 km/h", "3.5 mm", 3.5,
               0.7, "mm", "value", "Fig. 4"),
    MarkerSpec("front_axle_displacement_230", "front axle displacement at 230 km/h", "22 mm",
               22.0, 3.0, "mm", "value", "Fig. 4"),
    MarkerSpec("front_tyre_deflection_230", "front tyre deflection at 230 km/h", "15 mm", 15.0,
               2.0, "mm", "value", "Fig. 4"),
    MarkerSpec("rear_axle_displacement_230", "rear axle displacement at 230 km/h", "36 mm",
               36.0, 6.0, "mm", "value", "Fig. 4"),
    MarkerSpec("rear_tyre_deflection_230", "rear tyre deflection at 230 km/h", "18 mm", 18.0,
               2.0, "mm", "value", "Fig. 4", _CONFLICT_TYRE),
    MarkerSpec("stall_ride_height", "rear ride height where dC_z/dh_r = 0 (diffuser stall)",
               "about 20 mm", 20.0, 3.0, "mm", "value", "Figs. 2, 5"),
    MarkerSpec("stall_speed", "speed of the diffuser stall", "near 150 km/h", 150.0, 15.0,
               "km/h", "value", "Fig. 5"),
    MarkerSpec("front_end_bounce_min", "front-end bounce frequency, lowest over 70-230 km/h",
               "3.5 Hz", 3.5, 0.3, "Hz", "value", "Figs. 6, 7", _CONFLICT_NAMES),
    MarkerSpec("front_end_bounce_max", "front-end bounce frequency, highest over 70-230 km/h",
               "5.5 Hz", 5.5, 0.3, "Hz", "value", "Figs. 6, 7"),
    MarkerSpec("rear_end_bounce_min", "rear-end bounce frequency, lowest over 70-230 km/h",
               "6.3 Hz", 6.3, 0.3, "Hz", "value", "Figs. 6, 7", _CONFLICT_REAR_70),
    MarkerSpec("rear_end_bounce_max", "rear-end bounce frequency, highest over 70-230 km/h",
               "7.5 Hz", 7.5, 0.3, "Hz", "value", "Figs. 6, 7", _CONFLICT_FREQ),
    MarkerSpec("hop_max", "highest unsprung (hop) frequency, 0-230 km/h", "about 47 Hz", 47.0,
               5.0, "Hz", "value", "Fig. 7"),
    MarkerSpec("front_end_bounce_unstable_speed",
               "front-end bounce damping turns (and stays) negative above", "about 180 km/h",
               180.0, 15.0, "km/h", "value", "Figs. 7, 8", _CONFLICT_ONSET),
    MarkerSpec("pmi_front_ride_height_circuit1", "higher front ride height: PMI / baseline, "
               "circuit 1", "> 1 (PMI up)", None, None, "", "sign", "Fig. 14"),
    MarkerSpec("pmi_front_ride_height_circuit2", "higher front ride height: PMI / baseline, "
               "circuit 2", "> 1 (PMI up)", None, None, "", "sign", "Fig. 14"),
    MarkerSpec("pmi_rear_38_circuit1", "38 mm static rear ride height: PMI / baseline, "
               "circuit 1", "< 1 (below baseline)", None, None, "", "sign", "Fig. 14",
               _CONFLICT_PMI),
    MarkerSpec("pmi_rear_38_circuit2", "38 mm static rear ride height: PMI / baseline, "
               "circuit 2", "> 1 (above baseline)", None, None, "", "sign", "Fig. 14"),
    MarkerSpec("baseline_variance_drop", "baseline: sudden drop of the pitch-moment variance "
               "density near 150 km/h (largest fall in 135-165 km/h)", "present (Fig. 11)",
               None, None, "", "shape", "Fig. 11"),
    MarkerSpec("rear_38_variance_drop", "38 mm static rear ride height: no sudden drop of the "
               "pitch-moment variance density near 150 km/h (largest fall in 135-165 km/h)",
               "absent (Fig. 12)", None, None, "", "shape", "Fig. 12", _CONFLICT_38),
)
_SPEC_BY_KEY = {m.key: m for m in MARKERS}
#: Sign markers: key -> (variant, track index, expected side of 1: +1 above, -1 below).
_SIGN_MARKERS: dict[str, tuple[str, int, int]] = {
    "pmi_front_ride_height_circuit1": ("front-ride-height-plus", 0, +1),
    "pmi_front_ride_height_circuit2": ("front-ride-height-plus", 1, +1),
    "pmi_rear_38_circuit1": ("rear-ride-height-38", 0, -1),
    "pmi_rear_38_circuit2": ("rear-ride-height-38", 1, +1),
}


@dataclass(frozen=True)
class Marker:
    """One evaluated marker.

    Attributes
    ----------
    spec : MarkerSpec
    value : float
        Ours, in ``spec.unit`` (a PMI ratio for sign markers, the largest relative
        fall for shape markers); NaN when it does not occur.
    passed : bool
    detail : str
        How the value was found (e.g. the speed of a drop).
    """

    spec: MarkerSpec
    value: float
    passed: bool
    detail: str = ""

    @property
    def key(self) -> str:
        return self.spec.key

    @property
    def ours(self) -> str:
        """Our value as table text."""
        if not math.isfinite(self.value):
            return "none"
        if self.spec.kind == "sign":
            return f"{self.value:.3f}"
        if self.spec.kind == "shape":
            return f"{100 * self.value:.0f} % fall"
        return f"{self.value:.2f} {self.spec.unit}".rstrip()


@dataclass(frozen=True)
class MarkerResult:
    """Every marker of :data:`MARKERS` evaluated on one car.

    Attributes
    ----------
    car : str
    markers : tuple of Marker
        In :data:`MARKERS` order.
    """

    car: str
    markers: tuple[Marker, ...]

    def __getitem__(self, key: str) -> Marker:
        for m in self.markers:
            if m.key == key:
                return m
        raise KeyError(key)

    @property
    def n_passed(self) -> int:
        """How many markers pass."""
        return sum(m.passed for m in self.markers)

    @property
    def failed(self) -> tuple[str, ...]:
        """Keys of the markers that fail."""
        return tuple(m.key for m in self.markers if not m.passed)

    def rows(self) -> list[dict[str, Any]]:
        """One record per marker: marker, paper, ours, tolerance, pass, value, ..."""
        return [{
            "key": m.key, "marker": m.spec.description, "paper": m.spec.paper,
            "ours": m.ours, "tolerance": m.spec.tolerance_text,
            "result": "pass" if m.passed else "fail", "value": m.value, "unit": m.spec.unit,
            "figure": m.spec.figure, "detail": m.detail, "conflict": m.spec.conflict or "",
        } for m in self.markers]

    def frame(self) -> pd.DataFrame:
        """:meth:`rows` as a pandas DataFrame."""
        import pandas as pd

        return pd.DataFrame(self.rows())

    def markdown(self) -> str:
        """The marker table in Markdown (marker, paper, ours, tolerance, result)."""
        lines = [f"Paper markers on `{self.car}`: {self.n_passed} of {len(self.markers)} pass.",
                 "", "| marker | paper | ours | tolerance | result | figure |",
                 "|---|---|---|---|---|---|"]
        for m in self.markers:
            res = "pass" if m.passed else "**fail**"
            if not m.passed and m.spec.conflict:
                res += " (documented conflict)"
            lines.append(f"| {m.spec.description} | {m.spec.paper} | {m.ours} | "
                         f"{m.spec.tolerance_text} | {res} | {m.spec.figure} |")
        notes = [m for m in self.markers if m.detail]
        if notes:
            lines += ["", "Details:", ""]
            lines += [f"- {m.spec.description}: {m.detail}" for m in notes]
        return "\n".join(lines) + "\n"

    def csv(self) -> str:
        """The marker table as CSV (every column of :meth:`rows`)."""
        return self.frame().to_csv(index=False, float_format="%.10g", lineterminator="\n")


def _value_marker(key: str, value: float, detail: str = "") -> Marker:
    spec = _SPEC_BY_KEY[key]
    assert spec.target is not None and spec.tolerance is not None
    ok = math.isfinite(value) and abs(value - spec.target) <= spec.tolerance + 1e-9
    return Marker(spec, float(value), bool(ok), detail)


def _at(speed: FloatArray, values: FloatArray, kmh: float) -> float:
    i = int(np.argmin(np.abs(speed * KMH - kmh)))
    if abs(speed[i] * KMH - kmh) > 1e-6:
        return float(np.interp(kmh / KMH, speed, values))
    return float(values[i])


def _crossing(x: FloatArray, y: FloatArray, rising: bool) -> int | None:
    """Index ``i`` of the first sign change of ``y`` between ``i`` and ``i + 1``."""
    finite = np.isfinite(y[:-1]) & np.isfinite(y[1:])
    if rising:
        hit = finite & (y[:-1] < 0) & (y[1:] >= 0)
    else:
        hit = finite & (y[:-1] > 0) & (y[1:] <= 0)
    idx = np.flatnonzero(hit)
    return int(idx[0]) if idx.size else None


def quasi_static_markers(car: Car, result: ModesResult, front_gap_mm: float,
                         rear_gap_mm: float) -> list[Marker]:
    """Markers of the quasi-static sweep (paper Figs. 4-5) and the stall.

    Parameters
    ----------
    car : Car
    result : ModesResult
        From :func:`aeroride_cli.analysis.modes` on the paper grid.
    front_gap_mm, rear_gap_mm : float
        Bump-stop gaps at the spring as written in the setup file. [mm]
    """
    tr = result.trim
    v = tr.speed
    out = [_value_marker("front_gap", front_gap_mm), _value_marker("rear_gap", rear_gap_mm)]
    out.append(_value_marker("rear_ride_height_100",
                             _at(v, tr.ride_height_rear, BUMP_ENTRY_SPEED_KMH) * MM))
    out.append(_value_marker("rear_tyre_deflection_100",
                             _at(v, tr.tyre_deflection_rear, BUMP_ENTRY_SPEED_KMH) * MM))
    top = TOP_SPEED_KMH
    hf, hr = _at(v, tr.ride_height_front, top), _at(v, tr.ride_height_rear, top)
    df, dr = _at(v, tr.tyre_deflection_front, top), _at(v, tr.tyre_deflection_rear, top)
    out.append(_value_marker("front_axle_displacement_230", (car.ride_height_front - hf) * MM,
                             f"ride height {hf * MM:.1f} mm at {top:g} km/h"))
    out.append(_value_marker("front_tyre_deflection_230", df * MM,
                             f"suspension {(car.ride_height_front - hf - df) * MM:.1f} mm"))
    out.append(_value_marker("rear_axle_displacement_230", (car.ride_height_rear - hr) * MM,
                             f"ride height {hr * MM:.1f} mm at {top:g} km/h"))
    out.append(_value_marker("rear_tyre_deflection_230", dr * MM,
                             f"suspension {(car.ride_height_rear - hr - dr) * MM:.1f} mm"))
    c = coefficients(car.aero, tr.ride_height_front, tr.ride_height_rear)
    i = _crossing(v, c.cz_hr, rising=True)
    if i is None:
        h_stall = v_stall = float("nan")
        detail = "dC_z/dh_r does not change sign on the trim trajectory"
    else:
        t = -c.cz_hr[i] / (c.cz_hr[i + 1] - c.cz_hr[i])
        v_stall = float(v[i] + t * (v[i + 1] - v[i])) * KMH
        h_stall = float(tr.ride_height_rear[i] + t * (tr.ride_height_rear[i + 1]
                                                       - tr.ride_height_rear[i])) * MM
        detail = f"dC_z/dh_r changes sign at {v_stall:.1f} km/h"
    out.append(_value_marker("stall_ride_height", h_stall, detail))
    out.append(_value_marker("stall_speed", v_stall,
                             f"rear ride height {h_stall:.1f} mm there"))
    return out


def modal_markers(result: ModesResult) -> list[Marker]:
    """Markers of the modes (paper Figs. 6-8): frequency spans, hop, instability.

    Parameters
    ----------
    result : ModesResult
        From :func:`aeroride_cli.analysis.modes` on the paper grid (to 230 km/h at least).
        The modes are named by shape at each speed, as in the paper.
    """
    m = result.by_shape if result.by_shape is not None else result.modes
    v = m.speed * KMH
    lo, hi = MODE_RANGE_KMH
    sel = (v >= lo - 1e-6) & (v <= hi + 1e-6)
    f = m.frequency
    out = []
    for j, name in ((0, "front_end_bounce"), (1, "rear_end_bounce")):
        fj = f[sel, j]
        i_lo, i_hi = int(np.nanargmin(fj)), int(np.nanargmax(fj))
        out.append(_value_marker(f"{name}_min", float(fj[i_lo]),
                                 f"at {v[sel][i_lo]:g} km/h"))
        out.append(_value_marker(f"{name}_max", float(fj[i_hi]),
                                 f"at {v[sel][i_hi]:g} km/h"))
    upto = v <= TOP_SPEED_KMH + 1e-6
    hop = f[upto, 2:]
    k = np.unravel_index(int(np.nanargmax(hop)), hop.shape)
    out.append(_value_marker("hop_max", float(hop[k]),
                             f"{('front hop', 'rear hop')[k[1]]} at {v[upto][k[0]]:g} km/h"))
    z = m.damping_ratio[:, 0]
    i = _crossing(v, z, rising=False)
    if i is None:
        out.append(_value_marker("front_end_bounce_unstable_speed", float("nan"),
                                 f"damping ratio stays positive (lowest "
                                 f"{np.nanmin(z[upto]):.3f})"))
    else:
        vc = float(v[i] + (v[i + 1] - v[i]) * z[i] / (z[i] - z[i + 1]))
        after = (v > vc) & upto
        stays = bool(np.all(z[after] < 0))
        mk = _value_marker("front_end_bounce_unstable_speed", vc,
                           f"damping ratio {np.nanmin(z[upto]):.3f} at worst; "
                           + ("negative from there to 230 km/h" if stays
                              else "positive again below 230 km/h"))
        if not stays:
            mk = Marker(mk.spec, mk.value, False, mk.detail)
        out.append(mk)
    return out


def variance_drop(vd: VarianceDensity, window_kmh: tuple[float, float] = DROP_WINDOW_KMH
                  ) -> tuple[float, float]:
    """Largest relative fall of the pitch-moment variance density inside a speed window.

    ``max over V1 < V2 in the window of 1 - sigma^2(V2) / sigma^2(V1)`` on the analysis
    grid (0 when the density only rises there).

    Returns
    -------
    drop : float
        The fraction. [-]
    speed : float
        Where the fall ends (the local low), NaN without a fall. [km/h]
    """
    v = vd.speed * KMH
    sel = (v >= window_kmh[0] - 1e-6) & (v <= window_kmh[1] + 1e-6) & vd.valid
    y = vd.pitch_moment[sel]
    vs = v[sel]
    if y.size < 2:
        return 0.0, float("nan")
    peak = np.maximum.accumulate(y)
    with np.errstate(divide="ignore", invalid="ignore"):
        fall = np.where(peak > 0, 1.0 - y / peak, 0.0)
    i = int(np.argmax(fall))
    if fall[i] <= 0:
        return 0.0, float("nan")
    return float(fall[i]), float(vs[i])


def _drop_marker(key: str, vd: VarianceDensity, expect: bool) -> Marker:
    drop, at = variance_drop(vd)
    present = drop >= DROP_THRESHOLD
    detail = (f"largest fall {100 * drop:.0f} % (threshold {100 * DROP_THRESHOLD:.0f} %)"
              + (f", low at {at:g} km/h" if math.isfinite(at) else ""))
    return Marker(_SPEC_BY_KEY[key], drop, present == expect, detail)


def index_markers(run: PaperRun) -> list[Marker]:
    """Fig. 11, 12 and 14 markers from a :class:`PaperRun` (needs the first two variants)."""
    out = []
    for key, (variant, k, side) in _SIGN_MARKERS.items():
        res = run.normalised(variant)[k]
        ratio = res.pmi_normalised if res.pmi_normalised is not None else float("nan")
        ok = math.isfinite(ratio) and (ratio - 1.0) * side > 0
        base = run.indices["baseline"][k]
        def pmi(r: IndexResult) -> str:
            return "incomplete" if r.pmi is None else f"{r.pmi:.4g}"

        detail = f"{res.track}: PMI {pmi(res)} vs baseline {pmi(base)} N^2 m^2 m/s"
        if base.grid_dependent or res.grid_dependent:
            detail += " (grid-dependent: a damping ratio crosses zero in range)"
        out.append(Marker(_SPEC_BY_KEY[key], float(ratio), bool(ok), detail))
    out.append(_drop_marker("baseline_variance_drop", run.densities["baseline"], True))
    out.append(_drop_marker("rear_38_variance_drop", run.densities["rear-ride-height-38"],
                            False))
    return out


# ---------------------------------------------------------------------------------------
# the run


@dataclass(frozen=True)
class PaperRun:
    """Everything the paper's markers and figures need, computed once.

    Attributes
    ----------
    car : Car
        The baseline.
    setup : dict
        Its setup mapping (file units).
    variants : dict of str to Car
        The Fig. 12 variants by key.
    settings : Settings
    tracks : tuple of Track
        Circuits 1 and 2.
    modes : ModesResult
        Baseline trim, linear models and modes on the paper grid.
    densities : dict of str to VarianceDensity
        ``"baseline"`` and every variant key.
    indices : dict of str to list of IndexResult
        Per density key, one per track.
    """

    car: Car
    setup: dict[str, Any]
    variants: dict[str, Car]
    settings: Settings
    tracks: tuple[Track, ...]
    modes: ModesResult
    densities: dict[str, VarianceDensity]
    indices: dict[str, list[IndexResult]] = field(default_factory=dict)

    def normalised(self, key: str) -> list[IndexResult]:
        """The indices of a variant normalised to the baseline, one per track."""
        return [normalise(r, b) for r, b in zip(self.indices[key], self.indices["baseline"],
                                                strict=True)]


def run_paper(setup: Mapping[str, Any] | None = None, source: str = "f3-baseline",
              variants: Mapping[str, Car] | None = None, settings: Settings | None = None,
              tracks: Sequence[Track] | None = None, keys: Iterable[str] | None = None
              ) -> PaperRun:
    """Compute the trim, modes and variance densities of the car and its variants.

    Parameters
    ----------
    setup : mapping, optional
        Baseline setup (file units); default the bundled ``f3-baseline``.
    source : str
        Name of the setup for messages.
    variants : mapping of str to Car, optional
        The Fig. 12 variants; default built from ``setup`` by :func:`variant_setup`.
    settings : Settings, optional
        Default :func:`paper_settings`.
    tracks : sequence of Track, optional
        Default circuits 1 and 2.
    keys : iterable of str, optional
        Only these variants (the Fig. 14 markers need the first two).
    """
    from aeroride_cli.io import car_from_dict, read_yaml, resolve_setup

    if setup is None:
        path = resolve_setup(None)
        setup, source = read_yaml(path), str(path)
    setup = copy.deepcopy(dict(setup))
    car = car_from_dict(setup, source)
    settings = settings or paper_settings()
    tracks = tuple(tracks) if tracks is not None else paper_tracks()
    wanted = list(keys) if keys is not None else [v.key for v in VARIANTS]
    if variants is None:
        variants = {k: car_from_dict(variant_setup(setup, k), f"{source} [{k}]")
                    for k in wanted}
    cars = {"baseline": car, **{k: variants[k] for k in wanted}}
    mres = modes(car, settings)
    densities = {k: variance_density(c, settings, tracks) for k, c in cars.items()}
    road = settings.road_class
    indices = {k: [index_from_density(vd, t, road) for t in tracks]
               for k, vd in densities.items()}
    return PaperRun(car, setup, {k: variants[k] for k in wanted}, settings, tracks, mres,
                    densities, indices)


def _gap_mm(setup: Mapping[str, Any], axle: str) -> float:
    stop = setup.get(axle, {}).get("bump_stop")
    return float(stop["gap"]) if stop else float("nan")


def evaluate_markers(run: PaperRun) -> MarkerResult:
    """Evaluate every marker of :data:`MARKERS` on a :class:`PaperRun`.

    The run must include the variants ``front-ride-height-plus`` and
    ``rear-ride-height-38``.
    """
    ms = quasi_static_markers(run.car, run.modes, _gap_mm(run.setup, "front"),
                              _gap_mm(run.setup, "rear"))
    ms += modal_markers(run.modes)
    ms += index_markers(run)
    by_key = {m.key: m for m in ms}
    return MarkerResult(run.car.name, tuple(by_key[s.key] for s in MARKERS))


# ---------------------------------------------------------------------------------------
# figures


#: Figure files (:func:`aeroride_cli.report.paper_plots.write_paper`): name -> figure.
FIGURES: dict[str, str] = {
    "fig04_ride_heights.png": "Fig. 4",
    "fig05_aero_coefficients.png": "Fig. 5",
    "fig06_frequency_response.png": "Fig. 6",
    "fig07_frequencies_damping.png": "Fig. 7",
    "fig08_eigenvalues.png": "Fig. 8",
    "fig10_gain_vs_speed.png": "Fig. 10",
    "fig11_variance_density.png": "Fig. 11",
    "fig12_sensitivity.png": "Fig. 12",
    "fig13_aero_sensitivity.png": "Fig. 13",
    "fig14_pmi.png": "Fig. 14",
}
MARKER_FILES = ("markers.md", "markers.csv")
