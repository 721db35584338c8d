"""Batch manifests: read and validate a manifest (cars x tracks x sweeps) and turn it into
the cases of one run.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from aeroride_cli.constraints import Condition
from aeroride_cli.errors import InputError
from aeroride_cli.model.car import Track
from aeroride_cli.model.response import BAND_LIMITS
from aeroride_cli.sweep.parameters import parse_values
from aeroride_cli.sweep.runs import Case, sweep_case
from aeroride_cli.sweep.variants import PRESETS, Variant, VariantSpec, build_variant

__all__ = ["DEFAULT_TRACKS", "MANIFEST_KEYS", "MANIFEST_SETTINGS", "MANIFEST_SWEEP_KEYS",
           "Manifest", "ManifestSweep", "load_manifest", "manifest_cases"]

@dataclass(frozen=True)
class ManifestSweep:
    """One ``sweeps`` entry of a manifest.

    Attributes
    ----------
    name : str
    params : tuple of (name, values or None)
        One entry for ``param``, several for ``grid``; None = default range.
    preset : str or None
    key : str
        Where it is in the manifest (``sweeps[1]``), for messages.
    single : bool
        Given as ``param`` (else ``grid`` or ``preset``).
    """

    name: str
    params: tuple[tuple[str, tuple[float, ...] | None], ...]
    preset: str | None
    key: str
    single: bool = True


@dataclass(frozen=True)
class Manifest:
    """A validated batch manifest (see ``docs/sweep.md``).

    Attributes
    ----------
    path : Path
    cars : tuple of (label, Path)
    baseline : Path or None
        Every row is normalised to this car when given, else to each car itself.
    tracks : tuple of Path
    sweeps : tuple of ManifestSweep
    settings : dict
        ``speed_step`` [km/h], ``max_speed`` [km/h], ``band`` [Hz], ``road_class``:
        only the keys given.
    fail_above : float or None
    gates : tuple of Condition
        Conditions every row must satisfy (``gates:``, e.g.
        ``cpl_variation_front_normalised<=1.05``).
    """

    path: Path
    cars: tuple[tuple[str, Path], ...]
    baseline: Path | None
    tracks: tuple[Path, ...]
    sweeps: tuple[ManifestSweep, ...]
    settings: dict[str, Any]
    fail_above: float | None
    gates: tuple[Condition, ...] = ()


MANIFEST_KEYS = ("version", "cars", "baseline", "tracks", "sweeps", "settings", "fail_above",
                 "gates")
MANIFEST_SETTINGS = ("speed_step", "max_speed", "band", "road_class")
MANIFEST_SWEEP_KEYS = ("name", "param", "values", "grid", "preset")
DEFAULT_TRACKS = ("circuit1", "circuit2")


def _is_number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


def load_manifest(path: str | os.PathLike[str]) -> Manifest:
    """Read and validate a batch manifest.

    Raises
    ------
    InputError
        For an unreadable file or any unknown, missing or mistyped key, naming the
        file and the key path (``sweeps[1].values``).
    """
    from aeroride_cli.io import read_yaml, resolve_setup, resolve_track

    p = Path(path)
    src = str(p)
    data = read_yaml(p)
    if not isinstance(data, dict):
        raise InputError("the top level must be a mapping of keys", source=src)
    here = p.resolve().parent

    def err(key: str, message: str) -> InputError:
        return InputError(message, source=src, key=key)

    for k in data:
        if k not in MANIFEST_KEYS:
            raise err(str(k), f"unknown key (valid keys: {', '.join(MANIFEST_KEYS)})")
    version = data.get("version", 1)
    if version != 1:
        raise err("version", f"unsupported manifest version {version!r} (this is version 1)")

    def locate(arg: Any, key: str, resolve: Callable[[str], Path]) -> Path:
        if not isinstance(arg, str) or not arg.strip():
            raise err(key, f"expected a bundled name or a file path, got {arg!r}")
        try:
            found = resolve(arg)
        except InputError as exc:
            raise err(key, str(exc)) from None
        if not found.is_absolute():
            found = here / found
        if not found.is_file():
            if found.exists():
                raise err(key, f"{str(found)!r} is not a regular file (a named pipe, "
                               "device or directory); give the path of a file on disk")
            raise err(key, f"file {str(found)!r} not found")
        return found

    if "cars" not in data:
        raise err("cars", "missing: list the setups to run (bundled names or paths)")
    cars_raw = data["cars"]
    if not isinstance(cars_raw, list) or not cars_raw:
        raise err("cars", "expected a non-empty list of setups")
    cars: list[tuple[str, Path]] = []
    for i, item in enumerate(cars_raw):
        key = f"cars[{i}]"
        label = None
        if isinstance(item, dict):
            for k in item:
                if k not in ("setup", "label"):
                    raise err(f"{key}.{k}", "unknown key (valid keys: setup, label)")
            if "setup" not in item:
                raise err(f"{key}.setup", "missing")
            label = item.get("label")
            if label is not None and (not isinstance(label, str) or not label.strip()):
                raise err(f"{key}.label", f"expected a non-empty text, got {label!r}")
            item = item["setup"]
            key = f"{key}.setup"
        car_path = locate(item, key, resolve_setup)
        label = label or car_path.stem
        if any(label == lab for lab, _ in cars):
            raise err(f"cars[{i}]", f"two cars are labelled {label!r}: give a label")
        cars.append((label, car_path))
    baseline = None
    if data.get("baseline") is not None:
        baseline = locate(data["baseline"], "baseline", resolve_setup)
    tracks_raw = data.get("tracks", list(DEFAULT_TRACKS))
    if not isinstance(tracks_raw, list) or not tracks_raw:
        raise err("tracks", "expected a non-empty list of tracks")
    tracks = tuple(locate(t, f"tracks[{i}]", resolve_track) for i, t in enumerate(tracks_raw))

    settings_raw = data.get("settings") or {}
    if not isinstance(settings_raw, dict):
        raise err("settings", "expected a mapping")
    settings: dict[str, Any] = {}
    for k, v in settings_raw.items():
        key = f"settings.{k}"
        if k not in MANIFEST_SETTINGS:
            raise err(key, f"unknown key (valid keys: {', '.join(MANIFEST_SETTINGS)})")
        if k in ("speed_step", "max_speed"):
            if not _is_number(v) or v <= 0:
                raise err(key, f"expected a positive number of km/h, got {v!r}")
            settings[k] = float(v)
        elif k == "band":
            lo, hi = BAND_LIMITS
            if (not isinstance(v, list) or len(v) != 2 or not all(_is_number(x) for x in v)
                    or not lo <= v[0] < v[1] <= hi):
                raise err(key, f"expected [f1, f2] with {lo:g} <= f1 < f2 <= {hi:g} in Hz, "
                               f"got {v!r}")
            settings[k] = (float(v[0]), float(v[1]))
        else:
            if not isinstance(v, str) or v.strip().upper() not in tuple("ABCDEFGH"):
                raise err(key, f"expected an ISO 8608 road class A..H, got {v!r}")
            settings[k] = v.strip().upper()

    fail_above = data.get("fail_above")
    if fail_above is not None:
        if not _is_number(fail_above):
            raise err("fail_above", f"expected a number, got {fail_above!r}")
        fail_above = float(fail_above)

    sweeps_raw = data.get("sweeps") or []
    if not isinstance(sweeps_raw, list):
        raise err("sweeps", "expected a list of sweeps")
    sweeps: list[ManifestSweep] = []
    for i, s in enumerate(sweeps_raw):
        key = f"sweeps[{i}]"
        sweeps.append(_manifest_sweep(s, key, err))
    names = [s.name for s in sweeps]
    for i, n in enumerate(names):
        if n in names[:i]:
            raise err(f"sweeps[{i}].name", f"two sweeps are named {n!r}: give a name")
    gates = _manifest_gates(data.get("gates"), src)
    return Manifest(p, tuple(cars), baseline, tracks, tuple(sweeps), settings, fail_above,
                    gates)


def _manifest_gates(raw: Any, src: str) -> tuple[Condition, ...]:
    """The ``gates`` of a manifest: a list of conditions ``NAME<=X`` on any index,
    metric or normalised ratio (:mod:`aeroride_cli.constraints`)."""
    from aeroride_cli.constraints import parse_condition

    if raw is None:
        return ()
    if not isinstance(raw, list):
        raise InputError(f"expected a list of conditions such as "
                         f"'cpl_variation_front_normalised<=1.05', got {raw!r}",
                         source=src, key="gates")
    return tuple(parse_condition(g, key=f"gates[{i}]", source=src) if isinstance(g, str)
                 else parse_condition(repr(g), key=f"gates[{i}]", source=src)
                 for i, g in enumerate(raw))


def _manifest_values(v: Any, key: str, err: Callable[[str, str], InputError]
                     ) -> tuple[float, ...] | None:
    if v is None:
        return None
    if isinstance(v, str):
        try:
            return tuple(parse_values(v))
        except InputError as exc:
            raise err(key, str(exc)) from None
    if _is_number(v):
        return (float(v),)
    if isinstance(v, list) and v and all(_is_number(x) for x in v):
        return tuple(float(x) for x in v)
    raise err(key, f"expected a list of numbers or 'start:stop:step', got {v!r}")


def _manifest_sweep(s: Any, key: str, err: Callable[[str, str], InputError]) -> ManifestSweep:
    if not isinstance(s, dict):
        raise err(key, "expected a mapping with param (and values), grid or preset")
    for k in s:
        if k not in MANIFEST_SWEEP_KEYS:
            raise err(f"{key}.{k}",
                      f"unknown key (valid keys: {', '.join(MANIFEST_SWEEP_KEYS)})")
    kinds = [k for k in ("param", "grid", "preset") if k in s]
    if len(kinds) != 1:
        raise err(key, "give exactly one of param (with optional values), grid or preset")
    if "values" in s and "param" not in s:
        raise err(f"{key}.values", "values go with param")
    name = s.get("name")
    if name is not None and (not isinstance(name, str) or not name.strip()):
        raise err(f"{key}.name", f"expected a non-empty text, got {name!r}")
    if "preset" in s:
        if s["preset"] not in PRESETS:
            raise err(f"{key}.preset", f"unknown preset {s['preset']!r} "
                                       f"(presets: {', '.join(PRESETS)})")
        return ManifestSweep(name or str(s["preset"]), (), str(s["preset"]), key)
    if "param" in s:
        if not isinstance(s["param"], str) or not s["param"].strip():
            raise err(f"{key}.param", f"expected a parameter name, got {s['param']!r}")
        params: tuple[tuple[str, tuple[float, ...] | None], ...] = (
            (s["param"].strip(), _manifest_values(s.get("values"), f"{key}.values", err)),)
    else:
        grid = s["grid"]
        if not isinstance(grid, dict) or not grid:
            raise err(f"{key}.grid", "expected a mapping of parameter -> values")
        params = tuple((str(k), _manifest_values(v, f"{key}.grid.{k}", err))
                       for k, v in grid.items())
    return ManifestSweep(name or ";".join(n for n, _ in params), params, None, key,
                         single="param" in s)


def _setup_dict(path: Path) -> dict[str, Any]:
    from aeroride_cli.io import load_setup, setup_to_dict

    return setup_to_dict(load_setup(path))


def manifest_cases(m: Manifest) -> tuple[list[Case], list[Track]]:
    """The cases and tracks of a batch manifest.

    Without ``baseline``: per car a case named by its label with its own rows
    (``param`` ``baseline``, normalised 1), and per car and sweep a case
    ``LABEL/SWEEP`` of the variants, normalised to the car. With ``baseline``: a case
    ``baseline`` (normalised 1), per car a case ``LABEL`` (``param`` ``setup``: the
    unswept car) and the sweep cases, all normalised to the baseline car.

    Raises
    ------
    InputError
        Naming the manifest and the key of the car, track or sweep at fault.
    """
    from aeroride_cli.io import load_track

    src = str(m.path)

    def wrapped(key: str, fn: Callable[[], Any], options: Mapping[str, str] | None = None
                ) -> Any:
        try:
            return fn()
        except InputError as exc:
            message, where = str(exc), key
            if options and exc.key is not None and exc.key in options:
                # A command-line option named in the message -> the manifest's key.
                message = message.removeprefix(f"{exc.key}: ")
                where = f"{key}.{options[exc.key]}"
            raise InputError(message, source=src, key=where) from None

    tracks = [wrapped(f"tracks[{i}]", functools.partial(load_track, t))
              for i, t in enumerate(m.tracks)]
    base_ref: Variant | None = None
    cases: list[Case] = []
    if m.baseline is not None:
        bpath = m.baseline
        bdict = wrapped("baseline", functools.partial(_setup_dict, bpath))
        base_ref = build_variant(bdict, VariantSpec("baseline", None, (), "baseline"), str(bpath))
        cases.append(Case("baseline", base_ref, ()))
    for i, (label, path) in enumerate(m.cars):
        data = wrapped(f"cars[{i}]", functools.partial(_setup_dict, path))
        own = build_variant(data, VariantSpec("baseline", None, (), "baseline"), str(path))
        if base_ref is None:
            ref = own
            cases.append(Case(label, own, ()))
        else:
            ref = base_ref
            setup_spec = VariantSpec("setup", None, (), "setup")
            cases.append(Case(label, ref, (Variant(setup_spec, own.car),),
                              include_reference=False))
        for s in m.sweeps:
            kind = "preset" if s.preset else ("param" if s.single else "grid")
            options = {"--param": kind, "--preset": kind,
                       "--values": "values" if kind == "param" else kind}
            case = wrapped(s.key, functools.partial(sweep_case, data, str(path), s.params,
                                                    s.preset), options)
            cases.append(Case(f"{label}/{s.name}", ref, case.variants, include_reference=False))
    return cases, tracks
