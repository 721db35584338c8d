"""Setup sweeps: parameter grids, parallel execution (joblib, dask), checkpoint and resume.

A sweep varies setup parameters of one car and compares the PMI of every variant
with the unswept car on several circuits (paper Figs. 12-14). The work is organised
so that nothing is done twice:

- **Once per car, not per track.** Each variant's variance density is computed once
  (:func:`aeroride_cli.analysis.variance_density_at`) on the analysis speeds of *all*
  the tracks, and integrated for each track afterwards
  (:func:`aeroride_cli.analysis.index_from_density`, cheap).
- **Once per distinct car.** Variants are identified by a hash of the SI car, the
  analysis settings, the speeds and the code of the model (:func:`point_key`); equal
  variants (a swept value equal to the baseline value, the same car in two batch
  cases) are computed once.
- **Once per run.** With a :class:`PointStore` every finished point is saved (one
  ``.npz`` per point, written atomically) as it completes; a re-run with the same
  arguments loads it instead of recomputing it.

Parallelism splits the sweep over setups: the worker :func:`density_worker` is a
top-level pure function of plain data (a :class:`~aeroride_cli.model.car.Car`,
:class:`~aeroride_cli.model.car.Settings` and the speed array) that joblib runs in
process (``n_jobs=1``), in local worker processes (loky) or on a dask.distributed
cluster. Every point is computed by the same function on the same inputs whatever the
engine, so results are bit-identical for any ``n_jobs`` and backend.

Values are applied to the setup in *file units* (mm, N/mm, ...) through
:func:`aeroride_cli.io.setup_to_dict` / :func:`aeroride_cli.io.car_from_dict`, so every
swept value is validated exactly like a setup file. The baseline car goes through the
same round trip, so a variant whose values equal the baseline's is the very same car
and its normalised PMI is exactly 1.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import hashlib
import io
import itertools
import math
import os
import re
import tempfile
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from aeroride_cli import __version__
from aeroride_cli.analysis import (
    IndexResult,
    VarianceDensity,
    analysis_speeds,
    concat_densities,
    index_from_density,
    normalise,
    variance_density_at,
)
from aeroride_cli.constraints import Condition
from aeroride_cli.errors import ComputationError, InputError
from aeroride_cli.model.car import Car, Settings, Track
from aeroride_cli.model.response import BAND_LIMITS
from aeroride_cli.model.trim import TrimResult
from aeroride_cli.pool import AUTO_PARALLEL_SPEEDS, effective_jobs
from aeroride_cli.units import clean

__all__ = [
    "ALIASES",
    "AUTO_PARALLEL_SPEEDS",
    "CHECKPOINT_DIR",
    "PAPER_CM_FACTORS",
    "PAPER_OFFSET",
    "PAPER_REAR_RIDE_HEIGHT",
    "PRESETS",
    "SOFT_SPRING_FACTOR",
    "SOFT_STIFF",
    "STIFF_TYRE_FACTOR",
    "Case",
    "CaseResult",
    "Manifest",
    "ManifestSweep",
    "Param",
    "PointStats",
    "PointStore",
    "SweepRun",
    "Variant",
    "VariantSpec",
    "aliases_hint",
    "apply_changes",
    "build_variant",
    "compute_densities",
    "default_values",
    "chunk_size",
    "density_chunk",
    "density_worker",
    "grid_variants",
    "load_manifest",
    "manifest_cases",
    "param_value",
    "parse_values",
    "point_key",
    "preset_variants",
    "resolve_param",
    "run_cases",
    "set_param",
    "soft_stiff_changes",
    "speed_chunks",
    "sweep_case",
    "variance_density_parallel",
]

# ---------------------------------------------------------------------------------------
# parallel speed chunks of one car (used by ``aeroride pmi``)

#: Speeds per chunk when a single car's grid is split over workers.
SPEED_CHUNK = 48


def speed_chunks(speeds: np.ndarray, size: int = SPEED_CHUNK) -> list[np.ndarray]:
    """Consecutive chunks of ``size`` speeds (the last one shorter)."""
    return [speeds[i:i + size] for i in range(0, speeds.size, size)]


def variance_density_parallel(car: Car, settings: Settings, tracks: tuple[Track, ...] = (),
                              n_jobs: int = 1, backend: str = "loky",
                              scheduler: str | None = None,
                              full_grid: bool = False) -> VarianceDensity:
    """:func:`aeroride_cli.analysis.variance_density` with the speed grid split over jobs.

    The speed grid is cut into chunks of a fixed size that does not depend on the
    number of jobs, so the result is bit-identical for any ``n_jobs``.

    Parameters
    ----------
    n_jobs : int
        Worker processes; 1 runs in process, -1 or 0 uses all cores.
    backend : {'loky', 'dask'}
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a dask.distributed scheduler (backend 'dask').
    full_grid : bool
        Also the speeds outside the tracks' ranges (for plots over 0-max speed).
    """
    speeds = analysis_speeds(settings, tracks, half_step=True, full_grid=full_grid)
    chunks = speed_chunks(speeds)
    if n_jobs == 1 and backend != "dask":
        parts = [variance_density_at(car, settings, c) for c in chunks]
    else:
        from joblib import Parallel, delayed

        jobs = -1 if n_jobs <= 0 else n_jobs
        if backend == "dask":
            from aeroride_cli.dask_backend import dask_context

            # Parallel() without ``backend``: the one dask_context selected. (A
            # ``backend="dask"`` string here hits a joblib 1.6 bug: nesting_level is
            # forwarded to the dask tasks.)
            with dask_context(scheduler):
                parts = Parallel(n_jobs=jobs)(
                    delayed(variance_density_at)(car, settings, c) for c in chunks)
        else:
            parts = Parallel(n_jobs=jobs)(
                delayed(variance_density_at)(car, settings, c) for c in chunks)
    return concat_densities(list(parts))


# ---------------------------------------------------------------------------------------
# parameters: aliases and key paths of the setup file

#: Short names of the swept parameters -> key path of the setup file (file units).
#: ``cm_scale`` has no key path: it multiplies every ``aero.cm`` coefficient.
from aeroride_cli.params import ALIAS_UNITS, ALIASES  # noqa: E402, F401  (re-exported)

CM_SCALE = "cm_scale"
#: Most values of one parameter, and most variants of one sweep.
MAX_VALUES = 10_000
#: Offsets of the default range of gaps and ride heights. [mm]
LENGTH_OFFSETS = (-4.0, -2.0, 0.0, 2.0, 4.0)
#: Factors of the default range of rates, damping and other non-zero values.
RATE_FACTORS = (0.8, 0.9, 1.0, 1.1, 1.2)
#: Default values of ``cm_scale`` (the paper's C_m -/+ 2 %).
CM_SCALE_VALUES = (0.98, 1.0, 1.02)

PathKey = tuple[str | int, ...]


def aliases_hint() -> str:
    """The sentence listing the valid ``--param`` names, appended to sweep errors."""
    return ("valid --param aliases: " + ", ".join(ALIASES)
            + "; or a key path of the setup file such as rear.bump_stop.gap, aero.cz.c0 or "
              "front.bump_stop.coefficients.0")


def _spec_error(message: str, key: str = "--param") -> InputError:
    return InputError(f"{message}; {aliases_hint()}", key=key)


@dataclass(frozen=True)
class Param:
    """A swept parameter.

    Attributes
    ----------
    name : str
        As given (an alias or a key path): the ``param`` column.
    path : tuple
        Key path in the setup mapping (``("rear", "bump_stop", "gap")``); empty for
        ``cm_scale``.
    kind : {'gap', 'ride_height', 'scale', 'value'}
        Decides the default range (:func:`default_values`).
    """

    name: str
    path: PathKey
    kind: str

    @property
    def dotted(self) -> str:
        """The key path as text (``rear.bump_stop.gap``; ``cm_scale`` for the scale)."""
        return ".".join(str(p) for p in self.path) if self.path else self.name


def _parse_path(text: str) -> PathKey:
    norm = re.sub(r"\[(\d+)\]", r".\1", text.strip())
    parts = norm.split(".")
    if not norm or any(not p for p in parts):
        raise _spec_error(f"unknown parameter {text!r}: not an alias and not a key path")
    return tuple(int(p) if p.isdigit() else p for p in parts)


def _walk(data: Any, path: PathKey, name: str) -> Any:
    node = data
    for depth, part in enumerate(path):
        where = ".".join(str(p) for p in path[:depth]) or "the top level"
        if isinstance(node, dict) and isinstance(part, str):
            if part not in node:
                keys = ", ".join(map(str, node)) or "none"
                raise _spec_error(f"unknown parameter {name!r}: no key {part!r} in {where} "
                                  f"(keys there: {keys})")
            node = node[part]
        elif isinstance(node, list) and isinstance(part, int):
            if part >= len(node):
                raise _spec_error(f"unknown parameter {name!r}: {where} has {len(node)} "
                                  f"entries (index 0..{len(node) - 1})")
            node = node[part]
        else:
            raise _spec_error(f"unknown parameter {name!r}: {where} has no entry {part!r}")
    return node


def resolve_param(name: str, setup: Mapping[str, Any]) -> Param:
    """The parameter named by an alias or a key path of the setup file.

    Parameters
    ----------
    name : str
        An alias of :data:`ALIASES` or a dotted key path (``rear.bump_stop.gap``,
        ``front.bump_stop.coefficients.0`` or ``coefficients[0]``).
    setup : mapping
        The baseline setup mapping (:func:`aeroride_cli.io.setup_to_dict`).

    Returns
    -------
    Param

    Raises
    ------
    InputError
        For a name that is neither an alias nor the path of a number in the setup; the
        message lists the valid aliases.
    """
    name = name.strip()
    if name in ALIASES:
        target = ALIASES[name]
        if target is None:
            return Param(name, (), "scale")
        path = _parse_path(target)
    else:
        path = _parse_path(name)
        if len(path) == 1 and path[0] not in setup:
            import difflib

            close = difflib.get_close_matches(name, list(ALIASES), n=1)
            hint = f" (did you mean {close[0]}?)" if close else ""
            raise _spec_error(f"unknown parameter {name!r}{hint}: not an alias and not a key "
                              "path of the setup file")
    value = _walk(setup, path, name)
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise _spec_error(f"parameter {name!r} is not a number in the setup file "
                          f"(it holds {value!r}); only numbers can be swept")
    dotted = ".".join(str(p) for p in path)
    if dotted.endswith("bump_stop.gap"):
        kind = "gap"
    elif dotted.startswith("static_ride_height."):
        kind = "ride_height"
    else:
        kind = "value"
    return Param(name, path, kind)


def param_value(setup: Mapping[str, Any], param: Param) -> float:
    """The baseline value of a parameter in file units (1.0 for ``cm_scale``)."""
    if not param.path:
        return 1.0
    return float(_walk(setup, param.path, param.name))


def set_param(setup: dict[str, Any], param: Param, value: float) -> None:
    """Set a parameter in a setup mapping, in place (file units).

    ``cm_scale`` multiplies every coefficient of ``aero.cm``. With an aerobalance map
    (``aero.ab``, ``C_m = (AB - 1) C_z``) the same scaling of ``C_m`` is
    ``AB' = 1 + k (AB - 1)``: ``ab.c0' = 1 + k (ab.c0 - 1)`` and every other ``ab``
    coefficient times ``k``; ``C_z`` is unchanged. This is exact: the polynomial of
    ``C_m`` is scaled by ``k`` at every ride height.
    """
    if not param.path:
        if value == 1.0:
            return
        aero = setup["aero"]
        if aero.get("cm") is not None:
            aero["cm"] = {k: v * value for k, v in aero["cm"].items()}
        else:
            aero["ab"] = {k: (1.0 + value * (v - 1.0) if k == "c0" else v * value)
                          for k, v in aero["ab"].items()}
        return
    node: Any = setup
    for part in param.path[:-1]:
        node = node[part]
    node[param.path[-1]] = float(value)


def _num(x: float) -> str:
    return f"{x:.12g}"


def parse_values(text: str, param: str = "") -> list[float]:
    """Values of ``--values``: ``V1,V2,...`` or ``start:stop:step`` (stop included).

    Raises
    ------
    InputError
        For text that is not a list of finite numbers or a valid range; the message
        lists the valid aliases.
    """
    what = f"{text!r}" + (f" ({param})" if param else "")
    raw = text.strip()
    if not raw:
        raise _spec_error(f"{what}: no values given", key="--values")
    if ":" in raw:
        parts = raw.split(":")
        if len(parts) != 3:
            raise _spec_error(f"{what}: a range is start:stop:step", key="--values")
        try:
            start, stop, step = (float(p) for p in parts)
        except ValueError:
            raise _spec_error(f"{what}: start, stop and step must be numbers",
                              key="--values") from None
        if not all(math.isfinite(x) for x in (start, stop, step)) or step == 0:
            raise _spec_error(f"{what}: start, stop and step must be finite, step non-zero",
                              key="--values")
        span = (stop - start) / step
        if span < -1e-9:
            raise _spec_error(f"{what}: the step goes away from stop", key="--values")
        n = int(math.floor(span + 1e-9)) + 1
        if n > MAX_VALUES:
            raise _spec_error(f"{what}: {n} values (at most {MAX_VALUES})", key="--values")
        return [clean(start + i * step) for i in range(n)]
    out = []
    for item in raw.split(","):
        try:
            x = float(item)
        except ValueError:
            raise _spec_error(f"{what}: {item.strip()!r} is not a number",
                              key="--values") from None
        if not math.isfinite(x):
            raise _spec_error(f"{what}: {item.strip()!r} is not finite", key="--values")
        out.append(x)
    if len(out) > MAX_VALUES:
        raise _spec_error(f"{what}: {len(out)} values (at most {MAX_VALUES})", key="--values")
    return out


def default_values(param: Param, base: float) -> list[float]:
    """A sensible range around the baseline value (file units).

    Gaps and ride heights: the baseline -4, -2, 0, +2, +4 mm, values below 0 (gaps)
    or at or below 0 (ride heights) dropped and replaced above, so there are always
    5 values. ``cm_scale``: 0.98, 1.0, 1.02. Anything else: the baseline times 0.8,
    0.9, 1.0, 1.1, 1.2.

    Raises
    ------
    InputError
        For a zero baseline value of a generic key path (no scale to vary around).
    """
    if param.kind == "scale":
        return list(CM_SCALE_VALUES)
    if param.kind in ("gap", "ride_height"):
        def ok(x: float) -> bool:
            return x >= 0 if param.kind == "gap" else x > 0

        vals = [base if d == 0 else clean(base + d) for d in LENGTH_OFFSETS]
        vals = [v for v in vals if ok(v)]
        while len(vals) < len(LENGTH_OFFSETS):
            vals.append(clean(vals[-1] + 2.0))
        return vals
    if base == 0:
        raise _spec_error(f"{param.name} is 0 in the setup: there is no default range "
                          "around it, give --values", key="--values")
    return [base if f == 1.0 else clean(base * f) for f in RATE_FACTORS]


# ---------------------------------------------------------------------------------------
# variants


@dataclass(frozen=True)
class VariantSpec:
    """One variant of a sweep: the changes to the baseline setup and its labels.

    Attributes
    ----------
    param : str
        The ``param`` column: the parameter name, names joined by ``;`` for a grid,
        ``baseline`` for the unswept car, a preset entry's name.
    value : float, str or None
        The ``value`` column: the value in file units for one parameter, else
        ``name=value`` pairs joined by ``;`` (``rear_gap=4;front_gap=0``).
    changes : tuple of (Param, float)
        Applied in order.
    group : str
        The plot panel the variant is drawn in.
    """

    param: str
    value: float | str | None
    changes: tuple[tuple[Param, float], ...]
    group: str

    @property
    def label(self) -> str:
        """``param=value`` for messages and legends."""
        if self.value is None:
            return self.param
        if isinstance(self.value, str):
            return self.value
        return f"{self.param}={_num(self.value)}"


@dataclass(frozen=True)
class Variant:
    """A variant with its validated SI car."""

    spec: VariantSpec
    car: Car


def _pairs(changes: Sequence[tuple[Param, float]]) -> str:
    return ";".join(f"{p.name}={_num(v)}" for p, v in changes)


def grid_variants(setup: Mapping[str, Any],
                  params: Sequence[tuple[str, Sequence[float] | None]]
                  ) -> tuple[VariantSpec, list[VariantSpec]]:
    """The baseline and the full-factorial grid of the given parameters.

    Parameters
    ----------
    setup : mapping
        The baseline setup mapping (file units).
    params : sequence of (name, values or None)
        Values in file units; None picks :func:`default_values`. The first parameter
        varies slowest.

    Returns
    -------
    baseline : VariantSpec
        ``param='baseline'``; its ``value`` gives the baseline value(s) in the same
        form as the variants'.
    variants : list of VariantSpec
    """
    if not params:
        raise _spec_error("give at least one --param (or --preset paper)")
    resolved: list[tuple[Param, list[float]]] = []
    for name, values in params:
        p = resolve_param(name, setup)
        if any(q.name == p.name for q, _ in resolved):
            raise _spec_error(f"--param {p.name!r} given twice")
        base = param_value(setup, p)
        vals = list(values) if values is not None else default_values(p, base)
        if not vals:
            raise _spec_error(f"no values for {p.name}", key="--values")
        resolved.append((p, vals))
    size = math.prod(len(v) for _, v in resolved)
    if size > MAX_VALUES:
        raise _spec_error(f"the grid has {size} variants (at most {MAX_VALUES})",
                          key="--values")
    names = ";".join(p.name for p, _ in resolved)
    single = len(resolved) == 1
    base_changes = tuple((p, param_value(setup, p)) for p, _ in resolved)
    baseline = VariantSpec("baseline", base_changes[0][1] if single else _pairs(base_changes),
                           (), "baseline")
    variants = []
    for combo in itertools.product(*(vals for _, vals in resolved)):
        changes = tuple((p, float(v)) for (p, _), v in zip(resolved, combo, strict=True))
        value: float | str = changes[0][1] if single else _pairs(changes)
        variants.append(VariantSpec(names, value, changes, names))
    return baseline, variants


#: Presets of ``--preset``.
PRESETS = ("paper",)

# The paper's Fig. 12 changes, shared by ``--preset paper`` and ``aeroride paper``
# (:data:`aeroride_cli.paper.VARIANTS` picks its seven from these).

#: Offset of the ride-height and bump-stop gap variants. [mm]
PAPER_OFFSET = 2.0
#: The rear ride height the paper singles out (above 37 mm the diffuser does not
#: stall). [mm]
PAPER_REAR_RIDE_HEIGHT = 38.0
#: ``cm_scale`` values of the paper's centre-of-pressure variants (C_m -2 % and +2 %).
PAPER_CM_FACTORS = (0.98, 1.02)
#: Spring-rate factor and tyre-rate factor of the paper's "soft suspension, stiffer
#: tyre" variant.
SOFT_SPRING_FACTOR = 0.8
STIFF_TYRE_FACTOR = 1.2
#: Name (``param``) of that variant.
SOFT_STIFF = "soft_suspension_stiff_tyre"


def _around(base: float, lower: float, strict: bool) -> list[float]:
    """Baseline -2 and +2 mm, or +2 and +4 mm when -2 mm would go past ``lower``."""
    down = clean(base - PAPER_OFFSET)
    if down > lower or (not strict and down == lower):
        return [down, clean(base + PAPER_OFFSET)]
    return [clean(base + PAPER_OFFSET), clean(base + 2 * PAPER_OFFSET)]


def soft_stiff_changes(setup: Mapping[str, Any]) -> tuple[tuple[Param, float], ...]:
    """The changes of the paper's "soft suspension, stiffer tyre" variant: both spring
    rates times :data:`SOFT_SPRING_FACTOR`, both tyre rates times
    :data:`STIFF_TYRE_FACTOR` (file units)."""
    out = []
    for alias, factor in (("front_spring", SOFT_SPRING_FACTOR),
                          ("rear_spring", SOFT_SPRING_FACTOR),
                          ("front_tyre", STIFF_TYRE_FACTOR), ("rear_tyre", STIFF_TYRE_FACTOR)):
        p = resolve_param(alias, setup)
        out.append((p, clean(param_value(setup, p) * factor)))
    return tuple(out)


def apply_changes(setup: Mapping[str, Any], changes: Sequence[tuple[Param, float]]
                  ) -> dict[str, Any]:
    """A deep copy of a setup mapping with the changes applied in order (file units)."""
    data = copy.deepcopy(dict(setup))
    for p, v in changes:
        set_param(data, p, v)
    return data


def preset_variants(name: str, setup: Mapping[str, Any]
                    ) -> tuple[VariantSpec, list[VariantSpec]]:
    """The variants of a preset against the unswept car.

    ``paper`` is the set of the paper's Fig. 12, relative to the car's own values
    (file units):

    =========================  =============================================
    group (``param``)          values
    =========================  =============================================
    front_ride_height          baseline -2 and +2 mm
    rear_ride_height           baseline -2 and +2 mm, and 38 mm (the paper's
                               value above which the diffuser does not stall)
    front_gap, rear_gap        baseline -2 and +2 mm (+2 and +4 mm from 0)
    cm_scale                   0.98 and 1.02 (C_m -2 % and +2 %)
    soft_suspension_stiff_tyre spring rates x 0.8 and tyre rates x 1.2, both axles
    =========================  =============================================

    Raises
    ------
    InputError
        For an unknown preset.
    """
    if name != "paper":
        raise InputError(f"unknown preset {name!r} (presets: {', '.join(PRESETS)})",
                         key="--preset")

    def one(alias: str, values: Sequence[float]) -> list[VariantSpec]:
        p = resolve_param(alias, setup)
        return [VariantSpec(alias, float(v), ((p, float(v)),), alias) for v in values]

    hf = param_value(setup, resolve_param("front_ride_height", setup))
    hr = param_value(setup, resolve_param("rear_ride_height", setup))
    gf = param_value(setup, resolve_param("front_gap", setup))
    gr = param_value(setup, resolve_param("rear_gap", setup))
    rear = _around(hr, 0.0, strict=True)
    if PAPER_REAR_RIDE_HEIGHT != hr and PAPER_REAR_RIDE_HEIGHT not in rear:
        rear = sorted([*rear, PAPER_REAR_RIDE_HEIGHT])
    variants = (one("front_ride_height", _around(hf, 0.0, strict=True))
                + one("rear_ride_height", rear)
                + one("front_gap", _around(gf, 0.0, strict=False))
                + one("rear_gap", _around(gr, 0.0, strict=False))
                + one(CM_SCALE, PAPER_CM_FACTORS))
    soft = soft_stiff_changes(setup)
    variants.append(VariantSpec(SOFT_STIFF, _pairs(soft), soft, SOFT_STIFF))
    return VariantSpec("baseline", None, (), "baseline"), variants


def build_variant(setup: Mapping[str, Any], spec: VariantSpec, source: str) -> Variant:
    """Apply a variant to a copy of the setup and validate it like a setup file.

    Raises
    ------
    InputError
        When a swept value is refused (a negative gap, a non-positive rate...): the
        message names the setup, the variant and the key path, and lists the aliases.
    """
    from aeroride_cli.io import car_from_dict

    data = apply_changes(setup, spec.changes)
    if not spec.changes:
        return Variant(spec, car_from_dict(data, source))
    try:
        car = car_from_dict(data, f"{source} [{spec.label}]")
    except InputError as exc:
        raise InputError(f"bad value: {exc}; {aliases_hint()}", key="--values") from None
    return Variant(spec, car)


# ---------------------------------------------------------------------------------------
# points: identity, storage, computation


CHECKPOINT_DIR = ".aeroride-sweep"
"""Directory (inside ``--out``) of the saved points."""


@lru_cache(maxsize=1)
def _code_fingerprint() -> str:
    """Hash of the version and of the source of the model and analysis modules."""
    import aeroride_cli.analysis as analysis_mod
    import aeroride_cli.model as model_pkg

    h = hashlib.sha256(__version__.encode())
    files = [Path(analysis_mod.__file__)]
    files += sorted(Path(model_pkg.__file__).parent.glob("*.py"))
    for f in files:
        h.update(f.name.encode())
        try:
            h.update(f.read_bytes())
        except OSError:  # pragma: no cover - sources always present
            pass
    return h.hexdigest()


def point_key(car: Car, settings: Settings, speeds: np.ndarray) -> str:
    """Identity of a point: a hash of the SI car, the settings, the speeds and the code.

    The road class is left out (densities are per unit ``G_d(n0)``).
    """
    h = hashlib.sha256(_code_fingerprint().encode())
    h.update(repr(car).encode())
    h.update(repr(dataclasses.replace(settings, road_class=None)).encode())
    h.update(np.ascontiguousarray(speeds, dtype=np.float64).tobytes())
    return h.hexdigest()[:40]


def _write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and :func:`os.replace`."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def _density_arrays(vd: VarianceDensity) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for f in dataclasses.fields(vd):
        value = getattr(vd, f.name)
        if f.name == "trim":
            for t in dataclasses.fields(value) if value is not None else ():
                out[f"trim.{t.name}"] = np.asarray(getattr(value, t.name))
        else:
            out[f.name] = np.asarray(value)
    return out


def _density_from_arrays(arrays: Mapping[str, np.ndarray]) -> VarianceDensity:
    kw: dict[str, Any] = {}
    for f in dataclasses.fields(VarianceDensity):
        if f.name == "trim":
            kw["trim"] = TrimResult(**{t.name: arrays[f"trim.{t.name}"]
                                       for t in dataclasses.fields(TrimResult)}
                                    ) if "trim.speed" in arrays else None
        else:
            a = arrays[f.name]
            kw[f.name] = a.item() if a.ndim == 0 else a
    return VarianceDensity(**kw)


#: Name of the array that holds a point's key inside its file.
_KEY_ARRAY = "__key__"


def _check_density(vd: VarianceDensity, speeds: np.ndarray) -> bool:
    """``vd`` holds one value (row) per speed of ``speeds``, at exactly those speeds."""
    n = speeds.shape[0]
    if vd.speed.shape != speeds.shape or not np.array_equal(vd.speed, speeds):
        return False
    if not isinstance(vd.car, str) or not isinstance(vd.step, float):
        return False
    for name, a in _density_arrays(vd).items():
        if name in ("car", "step"):
            continue
        if a.ndim == 0 or a.shape[0] != n:
            return False
    return True


class PointStore:
    """Saved points of a sweep, one ``KEY.npz`` per point in a directory.

    Each file is written atomically (temporary file, then :func:`os.replace`), so a
    killed run leaves only whole points, and it holds its own key. A saved point is
    used only when it is a regular file that reads completely, holds the key it is
    filed under, the same speeds, and one value per speed in every array; anything
    else (an empty or truncated file, a file copied under another key, an unreadable
    file, a fifo) is treated as missing: the point is recomputed and saved again.
    """

    def __init__(self, directory: str | os.PathLike[str]) -> None:
        self.directory = Path(directory)
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            from aeroride_cli.errors import OutputError

            raise OutputError(f"cannot create {self.directory}: {exc.strerror}") from None

    def path(self, key: str) -> Path:
        """File of a point."""
        return self.directory / f"{key}.npz"

    def load(self, key: str, speeds: np.ndarray) -> VarianceDensity | None:
        """The saved density of a point, or None when it is missing or not trusted.

        Parameters
        ----------
        key : str
            The point's key (:func:`point_key`).
        speeds : numpy.ndarray
            The speeds the point must have been computed at. [m/s]
        """
        path = self.path(key)
        try:
            # A regular file only (is_file follows a link): a fifo or device there is
            # never opened.
            if not path.is_file():
                return None
            with np.load(path, allow_pickle=False) as npz:
                arrays = {k: npz[k] for k in npz.files}
            stored = arrays.get(_KEY_ARRAY)
            if stored is None or stored.shape != () or str(stored) != key:
                return None
            vd = _density_from_arrays(arrays)
            speeds = np.asarray(speeds, dtype=np.float64)
            if not _check_density(vd, speeds):
                return None
        except Exception:  # noqa: BLE001 - any damaged file is a missing point
            return None
        return vd

    def save(self, key: str, vd: VarianceDensity) -> None:
        """Save a point atomically, with its key."""
        buf = io.BytesIO()
        arrays = _density_arrays(vd)
        arrays[_KEY_ARRAY] = np.asarray(key)
        np.savez(buf, **arrays)  # type: ignore[arg-type]
        try:
            _write_atomic(self.path(key), buf.getvalue())
        except OSError as exc:
            from aeroride_cli.errors import OutputError

            raise OutputError(f"cannot save a sweep point in {self.directory}: "
                              f"{exc.strerror or exc}") from None


def density_worker(key: str, car: Car, settings: Settings, speeds: np.ndarray,
                   keep_trim: bool = True) -> tuple[str, VarianceDensity]:
    """The work of one point (top-level and pure, for joblib and dask workers).

    Returns
    -------
    (key, VarianceDensity)
        ``key`` passed through so unordered results can be matched.
    """
    return key, variance_density_at(car, settings, speeds, keep_trim=keep_trim)


#: Trims kept per worker process for :func:`density_chunk` (the setups of a sweep that
#: differ only in damping, masses or inertia share one).
TRIM_CACHE_SIZE = 64
_TRIMS: dict[tuple[object, ...], TrimResult] = {}


def _points(items: Sequence[tuple[str, Car]], settings: Settings, speeds: np.ndarray,
            keep_trim: bool) -> Iterator[tuple[str, VarianceDensity]]:
    """:func:`density_worker` of each item, one at a time, sharing trims.

    A car whose trim-relevant parameters (:func:`aeroride_cli.model.trim.trim_key`)
    and speeds equal those of a car already trimmed in this process takes over its
    suspension travels (:func:`aeroride_cli.model.trim.shared_trim`): the same numbers,
    bit for bit, without the solve.
    """
    from aeroride_cli.model.trim import find_operating_point, shared_trim, trim_key

    speed_id = np.ascontiguousarray(speeds, dtype=np.float64).tobytes()
    for k, car in items:
        tk = (trim_key(car), speed_id)
        known = _TRIMS.get(tk)
        if known is None:
            trim = find_operating_point(car, speeds)
            if len(_TRIMS) >= TRIM_CACHE_SIZE:
                _TRIMS.pop(next(iter(_TRIMS)))
            _TRIMS[tk] = trim
        else:
            trim = shared_trim(car, known)
        yield k, variance_density_at(car, settings, speeds, keep_trim=keep_trim, trim=trim)


def density_chunk(items: Sequence[tuple[str, Car]], settings: Settings, speeds: np.ndarray,
                  keep_trim: bool = True) -> list[tuple[str, VarianceDensity]]:
    """The work of a chunk of points: one task of a parallel sweep (top-level, pure).

    Each point is computed exactly as :func:`density_worker` computes it (trims shared
    only where they are bit-identical), so the result does not depend on how the
    points are chunked.

    Parameters
    ----------
    items : sequence of (key, Car)
    settings : Settings
    speeds : numpy.ndarray
        [m/s]
    keep_trim : bool
        Return the operating points (plots and saved points need them; tables do not,
        and they are most of the bytes sent back).
    """
    return list(_points(items, settings, speeds, keep_trim))


@dataclass(frozen=True)
class PointStats:
    """How the distinct points of a run were obtained.

    Attributes
    ----------
    total : int
        Distinct points (cars) of the run.
    computed : int
        Computed in this run.
    reused : int
        Loaded from the point store.
    """

    total: int
    computed: int
    reused: int


#: Measured cost of one setup at one analysis speed (trim, modes, integral), used to
#: size the chunks. [s]
SPEED_COST = 0.22e-3
#: Wanted duration of one task (a chunk of setups). [s]
TASK_SECONDS = 0.5
#: At least this many tasks per worker, so the workers finish together.
TASKS_PER_WORKER = 4


def chunk_size(n_points: int, n_speeds: int, workers: int) -> int:
    """Setups per task: about :data:`TASK_SECONDS` of work, and at least
    :data:`TASKS_PER_WORKER` tasks per worker."""
    by_cost = math.ceil(TASK_SECONDS / (SPEED_COST * max(n_speeds, 1)))
    by_balance = math.ceil(n_points / (TASKS_PER_WORKER * max(workers, 1)))
    return max(1, min(by_cost, by_balance))


def _chunks(todo: Sequence[tuple[str, Car]], size: int) -> list[list[tuple[str, Car]]]:
    return [list(todo[i:i + size]) for i in range(0, len(todo), size)]


def _execute(todo: Sequence[tuple[str, Car]], settings: Settings, speeds: np.ndarray,
             n_jobs: int, backend: str, scheduler: str | None, keep_trim: bool = True
             ) -> Iterator[tuple[str, VarianceDensity]]:
    """Run the worker on every point, yielding results as they complete (a chunk's
    points together, as the chunk returns)."""
    if not todo:
        return
    if backend == "dask":
        from aeroride_cli.dask_backend import dask_client

        with dask_client(scheduler, n_jobs) as client:
            from dask.distributed import as_completed

            workers = max(1, len(client.scheduler_info().get("workers", {})))
            size = chunk_size(len(todo), int(speeds.size), workers)
            futures = client.map(density_chunk, _chunks(todo, size), settings=settings,
                                 speeds=speeds, keep_trim=keep_trim, pure=False)
            for fut in as_completed(futures):
                yield from fut.result()
        return
    if backend != "loky":
        raise InputError(f"unknown backend {backend!r} (loky or dask)", key="--backend")
    jobs = effective_jobs(n_jobs, len(todo), int(speeds.size))
    if jobs == 1:
        yield from _points(todo, settings, speeds, keep_trim)
        return
    from concurrent.futures import FIRST_COMPLETED, wait

    from aeroride_cli.pool import executor

    ex = executor(jobs)
    size = chunk_size(len(todo), int(speeds.size), jobs)
    pending = {ex.submit(density_chunk, c, settings, speeds, keep_trim)
               for c in _chunks(todo, size)}
    try:
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                yield from fut.result()
    finally:
        for fut in pending:
            fut.cancel()


def compute_densities(cars: Sequence[Car], settings: Settings, speeds: np.ndarray, *,
                      n_jobs: int = 0, backend: str = "loky", scheduler: str | None = None,
                      store: PointStore | None = None, fresh: bool = False,
                      on_start: Callable[[int, int], None] | None = None,
                      on_point: Callable[[], None] | None = None,
                      keep_trim: bool = True,
                      ) -> tuple[list[VarianceDensity], PointStats]:
    """Variance densities of cars at the given speeds, each distinct car once.

    Parameters
    ----------
    cars : sequence of Car
    settings : Settings
    speeds : numpy.ndarray
        Analysis speeds of all the tracks. [m/s]
    n_jobs : int
        Worker processes: 1 runs in process, -1 all cores, 0 auto (in process for a
        small sweep, see :data:`AUTO_PARALLEL_SPEEDS`, else all cores). With dask, 0
        and -1 use all the cluster's workers.
    backend : {'loky', 'dask'}
    scheduler : str, optional
        ``tcp://HOST:PORT`` (dask); None starts an in-process dask cluster.
    store : PointStore, optional
        Points found there are loaded; computed points are saved there as they complete.
    fresh : bool
        Ignore (and overwrite) saved points.
    on_start : callable(n_to_compute, n_reused), optional
    on_point : callable(), optional
        Called after each computed point is saved (progress).
    keep_trim : bool
        Keep the operating points of computed points (plots need them). Always kept
        with a ``store``: a saved point serves any later run.

    Returns
    -------
    densities : list of VarianceDensity
        Aligned with ``cars``.
    stats : PointStats

    Raises
    ------
    ComputationError
        When a worker process dies; saved points are kept for a re-run.
    """
    speeds = np.asarray(speeds, dtype=np.float64)
    keys = [point_key(c, settings, speeds) for c in cars]
    unique: dict[str, Car] = {}
    for k, c in zip(keys, cars, strict=True):
        unique.setdefault(k, c)
    done: dict[str, VarianceDensity] = {}
    if store is not None and not fresh:
        for k in unique:
            vd = store.load(k, speeds)
            if vd is not None:
                done[k] = vd
    reused = len(done)
    todo = [(k, c) for k, c in unique.items() if k not in done]
    if on_start is not None:
        on_start(len(todo), reused)
    try:
        keep = keep_trim or store is not None
        for k, vd in _execute(todo, settings, speeds, n_jobs, backend, scheduler, keep):
            if store is not None:
                store.save(k, vd)
            done[k] = vd
            if on_point is not None:
                on_point()
    except Exception as exc:
        from joblib.externals.loky.process_executor import TerminatedWorkerError

        if isinstance(exc, TerminatedWorkerError):
            saved = f"; {len(done)} finished points are saved, re-run to resume" if store else ""
            raise ComputationError(f"a worker process died ({exc.__class__.__name__})"
                                   f"{saved}") from None
        raise
    return [done[k] for k in keys], PointStats(len(unique), len(todo), reused)


# ---------------------------------------------------------------------------------------
# cases and runs


@dataclass(frozen=True)
class Case:
    """Variants normalised against one reference car.

    Attributes
    ----------
    name : str
        The ``case`` column of a batch ('' for a single sweep).
    reference : Variant
        The car every row is normalised to (``pmi_normalised`` = 1 for it).
    variants : tuple of Variant
    include_reference : bool
        Give the reference its own rows (first).
    """

    name: str
    reference: Variant
    variants: tuple[Variant, ...]
    include_reference: bool = True


@dataclass(frozen=True)
class CaseResult:
    """The rows of a case.

    Attributes
    ----------
    case : Case
    rows : tuple of (Variant, IndexResult)
        Per variant (the reference first if included), per track in order; each
        index normalised to the reference on the same track.
    densities : tuple of (Variant, VarianceDensity)
        Per variant (reference first, always), for plots.
    references : tuple of IndexResult
        The reference's index on each track, in order (whether or not it has rows): an
        incomplete one leaves every normalised value of the case on that track None.
    """

    case: Case
    rows: tuple[tuple[Variant, IndexResult], ...]
    densities: tuple[tuple[Variant, VarianceDensity], ...]
    references: tuple[IndexResult, ...] = ()


@dataclass(frozen=True)
class SweepRun:
    """The result of :func:`run_cases`."""

    cases: tuple[CaseResult, ...]
    tracks: tuple[Track, ...]
    speeds: np.ndarray
    stats: PointStats


def run_cases(cases: Sequence[Case], settings: Settings, tracks: Sequence[Track], *,
              full_grid: bool = False, **compute: Any) -> SweepRun:
    """Compute every distinct car of the cases once and integrate it for each track.

    Parameters
    ----------
    cases : sequence of Case
    settings : Settings
    tracks : sequence of Track
    full_grid : bool
        Also the speeds outside the tracks' ranges (for plots over the whole range).
    **compute
        Passed to :func:`compute_densities` (``n_jobs``, ``backend``, ``scheduler``,
        ``store``, ``fresh``, ``on_start``, ``on_point``).

    Returns
    -------
    SweepRun
    """
    tracks = tuple(tracks)
    if not tracks:
        raise InputError("give at least one track", key="--track")
    speeds = analysis_speeds(settings, tracks, half_step=True, full_grid=full_grid)
    cars: list[Car] = []
    for c in cases:
        cars.append(c.reference.car)
        cars.extend(v.car for v in c.variants)
    densities, stats = compute_densities(cars, settings, speeds, **compute)
    road = settings.road_class
    out = []
    pos = 0
    for c in cases:
        ref_vd = densities[pos]
        var_vds = densities[pos + 1:pos + 1 + len(c.variants)]
        pos += 1 + len(c.variants)
        ref_idx = [index_from_density(ref_vd, t, road) for t in tracks]
        rows: list[tuple[Variant, IndexResult]] = []
        if c.include_reference:
            rows += [(c.reference, normalise(r, r)) for r in ref_idx]
        for v, vd in zip(c.variants, var_vds, strict=True):
            for t, r in zip(tracks, ref_idx, strict=True):
                rows.append((v, normalise(index_from_density(vd, t, road), r)))
        dens = ((c.reference, ref_vd), *zip(c.variants, var_vds, strict=True))
        out.append(CaseResult(c, tuple(rows), tuple(dens), tuple(ref_idx)))
    return SweepRun(tuple(out), tracks, speeds, stats)


# ---------------------------------------------------------------------------------------
# batch manifest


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


def sweep_case(setup: Mapping[str, Any], source: str,
               params: Sequence[tuple[str, Sequence[float] | None]] = (),
               preset: str | None = None, name: str = "") -> Case:
    """The case of one sweep of a setup: its baseline and its variants.

    Parameters
    ----------
    setup : mapping
        The setup mapping in file units (:func:`aeroride_cli.io.setup_to_dict`).
    source : str
        The setup file, for messages.
    params : sequence of (name, values or None)
        The grid (see :func:`grid_variants`); ignored with ``preset``.
    preset : str, optional
        A preset of :data:`PRESETS`.
    name : str
        The case name.

    Raises
    ------
    InputError
        For a bad parameter, value or preset (exit status 2).
    """
    if preset is not None:
        base_spec, specs = preset_variants(preset, setup)
    else:
        base_spec, specs = grid_variants(setup, params)
    reference = build_variant(setup, base_spec, source)
    variants = tuple(build_variant(setup, s, source) for s in specs)
    return Case(name, reference, variants)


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
