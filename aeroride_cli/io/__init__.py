"""Setup and track files: YAML -> validated (pydantic) -> SI dataclasses.

The only place engineering units (mm, N/mm, km/h, per corner) meet the SI, per-axle
:mod:`aeroride_cli.model.car` classes. Conversions, file -> model:

=========================  ==================  ==========================================
file key                   file unit           model
=========================  ==================  ==========================================
wheelbase, cg, ride h.     mm                  m (/ 1e3)
unsprung_mass              kg per corner       kg per axle (x 2)
tyre_rate                  N/mm per corner     N/m per axle (x 2e3)
spring_rate                N/mm at spring      N/m per corner at the spring (x 1e3)
damping                    N s/m per corner    N s/m per axle (x 2)
bump_stop.gap              mm at spring        m per corner at the spring (/ 1e3)
bump_stop.coefficients     N/mm^k, k = 1..4    N/m^k per corner (x 1e3, 1e6, 1e9, 1e12)
aero cz / cm / ab          per mm, mm^2, mm^3  per m, m^2, m^3 (:meth:`Poly2.from_mm`)
speed_range                km/h                m/s (/ 3.6)
=========================  ==================  ==========================================

Every refusal is an :class:`~aeroride_cli.errors.InputError` naming the file and the
key path.
"""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

import aeroride_cli
from aeroride_cli.errors import InputError
from aeroride_cli.io.maps import resolve_measured
from aeroride_cli.io.schema import (
    AxleModel,
    Poly2Model,
    SetupModel,
    TrackModel,
    format_validation_error,
)
from aeroride_cli.io.yamlsafe import read_yaml
from aeroride_cli.model.car import AeroMap, Axle, Car, Poly2, Track
from aeroride_cli.units import KMH, MM, N_PER_MM, clean

__all__ = [
    "DEFAULT_SETUP",
    "bundled_setup_names",
    "bundled_setups_dir",
    "bundled_track_names",
    "bundled_tracks_dir",
    "car_from_dict",
    "load_setup",
    "load_track",
    "read_yaml",
    "resolve_setup",
    "resolve_track",
    "setup_to_dict",
    "track_from_dict",
]

DEFAULT_SETUP = "f3-baseline"
"""Bundled setup used when a command is given none."""

CORNERS = 2
"""Corners per axle of a car described by a setup file."""

_BUMP_SCALE = (1e3, 1e6, 1e9, 1e12)  # N/mm^k -> N/m^k
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
_SUFFIXES = (".yaml", ".yml")


# ---------------------------------------------------------------------------------------
# bundled data


def _data_dir(kind: str) -> Path:
    package = Path(aeroride_cli.__file__).resolve().parent
    installed = package / "_data" / kind
    if installed.is_dir():
        return installed
    return package.parent / kind


def bundled_setups_dir() -> Path:
    """Directory of the bundled setups.

    Returns
    -------
    Path
        ``aeroride_cli/_data/setups`` in an installed wheel, else the checkout's
        top-level ``setups/`` (editable install or source tree).
    """
    return _data_dir("setups")


def bundled_tracks_dir() -> Path:
    """Directory of the bundled tracks (``_data/tracks`` or the checkout's ``tracks/``).

    Returns
    -------
    Path
    """
    return _data_dir("tracks")


def _names(directory: Path) -> list[str]:
    if not directory.is_dir():
        return []
    return sorted(p.stem for p in directory.iterdir() if p.suffix in _SUFFIXES and p.is_file())


def bundled_setup_names() -> list[str]:
    """Names of the bundled setups (file stems), sorted."""
    return _names(bundled_setups_dir())


def bundled_track_names() -> list[str]:
    """Names of the bundled tracks (file stems), sorted."""
    return _names(bundled_tracks_dir())


def _resolve(arg: str, directory: Path, what: str) -> Path:
    if not arg.strip():
        raise InputError(f"empty {what} name or path")
    if _NAME.match(arg) and Path(arg).suffix.lower() not in _SUFFIXES:
        for suffix in _SUFFIXES:
            candidate = directory / f"{arg}{suffix}"
            if candidate.is_file():
                return candidate
        if Path(arg).is_file():
            return Path(arg)
        names = ", ".join(_names(directory)) or "none found"
        raise InputError(
            f"unknown {what} {arg!r}: not a bundled {what} (bundled: {names}) "
            "and not a file",
        )
    return Path(arg)


def resolve_setup(arg: str | None) -> Path:
    """Path of a setup given on the command line.

    Parameters
    ----------
    arg : str or None
        None -> the bundled ``f3-baseline.yaml``; a bare name without a ``.yaml``
        suffix or directory (``f3-baseline``) -> the bundled ``setups/NAME.yaml``;
        anything else -> a path (existence is checked when it is read).

    Returns
    -------
    Path

    Raises
    ------
    InputError
        For a bare name that is neither bundled nor an existing file.
    """
    if arg is None:
        arg = DEFAULT_SETUP
    return _resolve(arg, bundled_setups_dir(), "setup")


def resolve_track(arg: str) -> Path:
    """Path of a track given on the command line.

    Parameters
    ----------
    arg : str
        A bundled name (``circuit1`` -> ``tracks/circuit1.yaml``) or a path.

    Returns
    -------
    Path

    Raises
    ------
    InputError
        For a bare name that is neither bundled nor an existing file.
    """
    return _resolve(arg, bundled_tracks_dir(), "track")


# ---------------------------------------------------------------------------------------
# setup


def _validate(model: type[BaseModel], data: dict[str, Any], source: str) -> Any:
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        message, key = format_validation_error(model, exc)
        err = InputError(message, source=source)
        err.key = key
        raise err from None


def _stem(source: str) -> str:
    return Path(source).stem or source


def _axle(m: AxleModel) -> Axle:
    gap = 0.0
    coefficients = (0.0, 0.0, 0.0, 0.0)
    if m.bump_stop is not None:
        gap = m.bump_stop.gap / MM
        padded = m.bump_stop.padded()
        coefficients = (padded[0] * _BUMP_SCALE[0], padded[1] * _BUMP_SCALE[1],
                        padded[2] * _BUMP_SCALE[2], padded[3] * _BUMP_SCALE[3])
    return Axle(
        unsprung_mass=CORNERS * m.unsprung_mass,
        tyre_rate=CORNERS * m.tyre_rate * N_PER_MM,
        spring_rate=m.spring_rate * N_PER_MM,
        motion_ratio=m.motion_ratio,
        damping=CORNERS * m.damping,
        bump_gap=gap,
        bump_coefficients=coefficients,
        corners=CORNERS,
    )


def _poly(m: Poly2Model) -> Poly2:
    return Poly2.from_mm(c0=m.c0, hf=m.hf, hr=m.hr, hf2=m.hf2, hr2=m.hr2, hfhr=m.hfhr,
                         hf3=m.hf3, hr3=m.hr3, hf2hr=m.hf2hr, hfhr2=m.hfhr2)


def car_from_dict(data: dict[str, Any], source: str) -> Car:
    """Validate a parsed setup mapping and convert it to an SI :class:`Car`.

    Parameters
    ----------
    data : dict
        The setup mapping in file units (docs/setup-format.md). ``aero.map`` (a CSV
        table) and ``<axle>.bump_stop.curve`` are fitted here (:mod:`aeroride_cli.io.maps`).
    source : str
        Where it came from (a path), for messages and as the directory that table
        paths are relative to; its stem names a car without ``name``.

    Returns
    -------
    Car
        SI, per axle where :class:`Car` says so.

    Raises
    ------
    InputError
        One error listing every unknown, missing, mistyped or non-physical key by
        dotted key path; ``key`` is the first one.
    """
    if not isinstance(data, dict):
        raise InputError("the top level must be a mapping of keys", source=source)
    measured = resolve_measured(data, source)
    m: SetupModel = _validate(SetupModel, measured.data, source)
    aero = AeroMap(
        reference_area=m.aero.reference_area,
        cz=_poly(m.aero.cz),
        cm=_poly(m.aero.cm) if m.aero.cm is not None else None,
        ab=_poly(m.aero.ab) if m.aero.ab is not None else None,
        air_density=m.aero.air_density,
        ride_height_reference=m.aero.ride_height_reference,
        fit=measured.aero,
    )
    front, rear = _axle(m.front), _axle(m.rear)
    if "front" in measured.bump_stops:
        front = replace(front, bump_fit=measured.bump_stops["front"])
    if "rear" in measured.bump_stops:
        rear = replace(rear, bump_fit=measured.bump_stops["rear"])
    return Car(
        sprung_mass=m.sprung_mass,
        pitch_inertia=m.pitch_inertia,
        wheelbase=m.wheelbase / MM,
        cg_to_front_axle=m.cg_to_front_axle / MM,
        ride_height_front=m.static_ride_height.front / MM,
        ride_height_rear=m.static_ride_height.rear / MM,
        front=front,
        rear=rear,
        aero=aero,
        name=m.name if m.name is not None else _stem(source),
    )


def load_setup(path: str | Path) -> Car:
    """Read, validate and convert a setup file.

    Parameters
    ----------
    path : str or Path
        The setup YAML file (use :func:`resolve_setup` for bundled names).

    Returns
    -------
    Car

    Raises
    ------
    InputError
        For any unreadable, hostile or invalid file, naming the file and key path.
    """
    return car_from_dict(read_yaml(path), str(path))


def _poly_dict(poly: Poly2) -> dict[str, float]:
    return {k: clean(v) for k, v in poly.to_mm().items()}


def _axle_dict(axle: Axle, where: str) -> dict[str, Any]:
    if axle.corners != CORNERS:
        raise ValueError(
            f"{where}: a setup file describes a {CORNERS}-corner axle, got corners={axle.corners}"
        )
    return {
        "unsprung_mass": clean(axle.unsprung_mass / CORNERS),
        "tyre_rate": clean(axle.tyre_rate / CORNERS / N_PER_MM),
        "spring_rate": clean(axle.spring_rate / N_PER_MM),
        "motion_ratio": clean(axle.motion_ratio),
        "damping": clean(axle.damping / CORNERS),
        "bump_stop": {
            "gap": clean(axle.bump_gap * MM),
            "coefficients": [clean(a / s) for a, s in zip(axle.bump_coefficients, _BUMP_SCALE,
                                                           strict=True)],
        },
    }


def setup_to_dict(car: Car) -> dict[str, Any]:
    """The setup-file mapping (file units, the keys of docs/setup-format.md) of an SI car.

    The inverse of :func:`car_from_dict`: ``car_from_dict(setup_to_dict(car), src)``
    equals ``car`` up to float rounding (values are rounded to 12 significant digits so
    the written YAML reads cleanly). Plain ``float``/``str``/``list``/``dict`` only, ready
    for ``yaml.safe_dump(..., sort_keys=False)``.

    Parameters
    ----------
    car : Car

    Returns
    -------
    dict

    Raises
    ------
    ValueError
        If an axle does not have 2 corners (a setup file cannot express it).
    """
    aero: dict[str, Any] = {
        "reference_area": clean(car.aero.reference_area),
        "air_density": clean(car.aero.air_density),
        "ride_height_reference": car.aero.ride_height_reference,
        "cz": _poly_dict(car.aero.cz),
    }
    if car.aero.cm is not None:
        aero["cm"] = _poly_dict(car.aero.cm)
    if car.aero.ab is not None:
        aero["ab"] = _poly_dict(car.aero.ab)
    return {
        "name": car.name,
        "sprung_mass": clean(car.sprung_mass),
        "pitch_inertia": clean(car.pitch_inertia),
        "wheelbase": clean(car.wheelbase * MM),
        "cg_to_front_axle": clean(car.cg_to_front_axle * MM),
        "static_ride_height": {
            "front": clean(car.ride_height_front * MM),
            "rear": clean(car.ride_height_rear * MM),
        },
        "front": _axle_dict(car.front, "front"),
        "rear": _axle_dict(car.rear, "rear"),
        "aero": aero,
    }


# ---------------------------------------------------------------------------------------
# track


def track_from_dict(data: dict[str, Any], source: str) -> Track:
    """Validate a parsed track mapping and convert it to an SI :class:`Track`.

    Parameters
    ----------
    data : dict
        The track mapping (speeds in km/h). ``speed_trace`` (a logged lap, see
        :mod:`aeroride_cli.io.traces`) is read here; without ``speed_range`` the range
        is the trace's lowest to highest speed.
    source : str
        Where it came from, for messages and as the directory a trace path is
        relative to; its stem names a track without ``name``.

    Returns
    -------
    Track
        Speeds in m/s, road class upper case.

    Raises
    ------
    InputError
    """
    if not isinstance(data, dict):
        raise InputError("the top level must be a mapping of keys", source=source)
    trace = None
    if "speed_trace" in data:
        from aeroride_cli.io.traces import read_speed_trace

        trace = read_speed_trace(data["speed_trace"], source)
        data = {k: v for k, v in data.items() if k != "speed_trace"}
        if "speed_range" not in data:
            data["speed_range"] = [min(trace.speed) * KMH, max(trace.speed) * KMH]
    m: TrackModel = _validate(TrackModel, data, source)
    return Track(
        name=m.name if m.name is not None else _stem(source),
        speed_min=m.speed_range[0] / KMH,
        speed_max=m.speed_range[1] / KMH,
        road_class=m.road_class,
        downforce=m.downforce or "",
        bump_level=m.bump_level or "",
        speed_trace=trace,
    )


def load_track(path_or_name: str | Path) -> Track:
    """Read, validate and convert a track file or bundled track.

    Parameters
    ----------
    path_or_name : str or Path
        A bundled name (``circuit1``) or a path to a track YAML file.

    Returns
    -------
    Track

    Raises
    ------
    InputError
    """
    path = path_or_name if isinstance(path_or_name, Path) else resolve_track(path_or_name)
    return track_from_dict(read_yaml(path), str(path))
