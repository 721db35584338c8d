"""The ``aeroride`` command line (Typer): parse options, call the library, print and save.

A thin layer. Command-line units (km/h, mm, Hz) are converted to SI here and in
:mod:`aeroride_cli.report`; the library works in SI. This is the only module that
turns an :class:`~aeroride_cli.errors.AeroRideError` into an exit status (0 success,
2 bad input, 1 a computation or output that failed, 3 a ``--fail-above`` gate): the
message goes to stderr as one paragraph, never a traceback. Heavy modules (NumPy,
pandas, matplotlib, the analysis) are imported inside the commands so that
``aeroride --help`` starts fast.

See ``docs/cli.md`` for every command, option, column and key.
"""

from __future__ import annotations

import functools
import math
import os
import re
import sys
import warnings
from collections.abc import Callable, Iterable, Sequence
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, TypeVar

import typer

from aeroride_cli import __version__
from aeroride_cli.errors import AeroRideError, ComputationError, GateError, InputError

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

    from aeroride_cli.model.car import Car, Settings, Track
    from aeroride_cli.report.files import OutDir

__all__ = ["app", "main"]

KMH = 3.6
ROAD_CLASSES = "ABCDEFGH"
#: Most speeds allowed on the analysis grid (at the given step), against runaway memory.
MAX_GRID_SPEEDS = 20_000
#: With ``--jobs 0`` (auto) the work runs in process below this many analysis speeds
#: (worker start-up would cost more than it saves); above it all cores are used.
AUTO_PARALLEL_SPEEDS = 4_000
DEBUG_ENV = "AERORIDE_DEBUG"

app = typer.Typer(
    name="aeroride",
    help="Pitch moment index (PMI) of high-downforce race cars: trim, modes, frequency "
         "response and the index of a 4-DoF half car with bump stops and an aero map.",
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    context_settings={"help_option_names": ["-h", "--help"]},
)


class OutputFormat(StrEnum):
    """``--format`` choices."""

    table = "table"
    csv = "csv"
    json = "json"


class Backend(StrEnum):
    """``--backend`` choices."""

    loky = "loky"
    dask = "dask"


# ---------------------------------------------------------------------------------------
# shared option types

CarArg = Annotated[str | None, typer.Argument(
    metavar="CAR", show_default=False,
    help="Setup file (YAML) or bundled setup name. Default: the bundled f3-baseline.")]
FormatOpt = Annotated[OutputFormat, typer.Option(
    "--format", "-f", case_sensitive=False, help="Output on stdout: table (people), csv or json.")]
OutOpt = Annotated[Path | None, typer.Option(
    "--out", "-o", metavar="DIR", show_default=False,
    help="Also write the table(s) and PNG plots into DIR (created if missing).")]
SpeedStepOpt = Annotated[float, typer.Option(
    "--speed-step", metavar="KMH", help="Speed-grid step [km/h].")]
MaxSpeedOpt = Annotated[float, typer.Option(
    "--max-speed", metavar="KMH",
    help="Highest grid speed [km/h]; extended to a track's highest speed when needed.")]
BandOpt = Annotated[tuple[float, float], typer.Option(
    "--band", metavar="F1 F2", help="Frequency band of the variance integral [Hz].")]
RoadClassOpt = Annotated[str | None, typer.Option(
    "--road-class", metavar="A..H", show_default=False,
    help="ISO 8608 road class, overriding the track's (default: the track's, C).")]

F = TypeVar("F", bound=Callable[..., Any])


# ---------------------------------------------------------------------------------------
# errors


def _paragraph(message: str) -> str:
    """One paragraph: no blank lines, no trailing whitespace."""
    lines = [ln.rstrip() for ln in str(message).strip().splitlines()]
    return "\n".join(ln for ln in lines if ln.strip())


def _error(message: str) -> None:
    typer.echo(f"aeroride: error: {_paragraph(message)}", err=True)


def _warn(message: str) -> None:
    typer.echo(f"aeroride: warning: {_paragraph(message)}", err=True)


def _info(message: str) -> None:
    typer.echo(f"aeroride: {message}", err=True)


def _debug() -> bool:
    return os.environ.get(DEBUG_ENV, "") not in ("", "0")


#: Exceptions that carry their own exit status through :func:`_handle_errors`. typer
#: bundles its own click (0.29+), so the real ``click`` package is not imported.
_PASS_THROUGH: tuple[type[BaseException], ...] = (typer.Exit, typer.Abort, *(
    c for c in typer.BadParameter.__mro__ if c.__name__ == "ClickException"))


def _handle_errors(fn: F) -> F:
    """Run a command, mapping domain errors to exit statuses (the CLI's only such place)."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            with warnings.catch_warnings():
                if not _debug():
                    warnings.simplefilter("ignore", RuntimeWarning)
                return fn(*args, **kwargs)
        except _PASS_THROUGH:
            raise
        except AeroRideError as exc:
            _error(str(exc))
            raise typer.Exit(exc.exit_code) from None
        except BrokenPipeError:
            raise typer.Exit(1) from None
        except Exception as exc:
            if _debug():
                import traceback

                traceback.print_exc(file=sys.stderr)
            _error(f"internal error: {type(exc).__name__}: {exc}. This is a bug in aeroride; "
                   f"rerun with {DEBUG_ENV}=1 for a traceback.")
            raise typer.Exit(1) from None

    return wrapper  # type: ignore[return-value]


# ---------------------------------------------------------------------------------------
# option checks and conversions (km/h -> m/s here)


def _finite_positive(value: float, option: str, unit: str) -> float:
    if not math.isfinite(value) or value <= 0:
        raise InputError(f"must be a positive number of {unit}, got {value:g}", key=option)
    return float(value)


def _settings(speed_step: float, max_speed: float, band: Sequence[float],
              road_class: str | None) -> Settings:
    """Checked analysis settings in SI from the command-line options."""
    from aeroride_cli.model.car import Settings

    step = _finite_positive(speed_step, "--speed-step", "km/h")
    top = _finite_positive(max_speed, "--max-speed", "km/h")
    if top < step:
        raise InputError(f"must be at least the speed step ({step:g} km/h), got {top:g}",
                         key="--max-speed")
    if top / step > MAX_GRID_SPEEDS:
        raise InputError(f"too small: {top:g} km/h in steps of {step:g} km/h gives "
                         f"{top / step:.0f} speeds (at most {MAX_GRID_SPEEDS})",
                         key="--speed-step")
    f1, f2 = _band(band, "--band")
    return Settings(speed_step=step / KMH, max_speed=top / KMH, band=(f1, f2),
                    road_class=_road_class(road_class))


def _band(band: Sequence[float], key: str) -> tuple[float, float]:
    """A checked frequency band ``(f1, f2)`` within :data:`BAND_LIMITS`. [Hz]"""
    from aeroride_cli.model.response import BAND_LIMITS

    f1, f2 = (float(x) for x in band)
    lo, hi = BAND_LIMITS
    if not (math.isfinite(f1) and math.isfinite(f2)) or f1 <= 0:
        raise InputError(f"frequencies must be positive and finite [Hz], got {f1:g} {f2:g}",
                         key=key)
    if f1 >= f2:
        raise InputError(f"the lower frequency must be below the upper one, got {f1:g} {f2:g}",
                         key=key)
    if f1 < lo or f2 > hi:
        raise InputError(f"the band must lie within {lo:g}-{hi:g} Hz (beyond it the point-contact "
                         f"tyre and the ISO 8608 road do not hold), got {f1:g} {f2:g}",
                         key=key)
    return f1, f2


def _road_class(value: str | None) -> str | None:
    if value is None:
        return None
    cls = value.strip().upper()
    if len(cls) != 1 or cls not in ROAD_CLASSES:
        raise InputError(f"must be an ISO 8608 class A..H, got {value!r}", key="--road-class")
    return cls


def _load_car(arg: str | None, option: str = "CAR") -> tuple[Path, Car]:
    """Resolve and load a setup; its physical sanity warnings go to stderr."""
    path, car, _ = _load_car_checked(arg, option)
    return path, car


def _load_track(arg: str) -> tuple[Path, Track]:
    """Resolve (a bundled name or a path) and load a ``--track``."""
    from aeroride_cli.io import load_track, resolve_track

    try:
        path = resolve_track(arg)
    except InputError as exc:
        raise InputError(str(exc), key="--track") from None
    if not path.exists():
        raise InputError(f"track file {str(path)!r} not found", key="--track")
    return path, load_track(path)


def _load_car_checked(arg: str | None, option: str = "CAR", label: str = ""
                      ) -> tuple[Path, Car, list[str]]:
    """Resolve and load a setup and check it (:mod:`aeroride_cli.sanity`).

    The warnings (``[label ]FILE: key.path: ...``) are printed on stderr and returned
    for the JSON ``warnings`` list.
    """
    from aeroride_cli.io import load_setup, resolve_setup
    from aeroride_cli.sanity import check_car

    try:
        path = resolve_setup(arg)
    except InputError as exc:
        raise InputError(str(exc), key=option) from None
    if not path.exists():
        raise InputError(f"setup file {str(path)!r} not found", key=option)
    car = load_setup(path)
    found = [f"{label}{path}: {w}" for w in check_car(car)]
    for w in found:
        _warn(w)
    if car.aero.fit is not None or car.front.bump_fit is not None or car.rear.bump_fit is not None:
        from aeroride_cli.fit import measured_fit_notes

        for note in measured_fit_notes(car):
            _info(f"{label}{path}: {note}")
    return path, car, found


def _measured(car: Car, speed: Any, hf: Any, hr: Any, found: list[str]) -> dict[str, Any]:
    """Warn about trims outside a measured aero map's range (added to ``found``); the
    ``measured_data`` JSON entry of the fits behind ``car`` (empty when none)."""
    from aeroride_cli.fit import map_range_warnings, measured_fit_doc

    for w in map_range_warnings(car, speed, hf, hr):
        found.append(w)
        _warn(w)
    doc = measured_fit_doc(car)
    return {"measured_data": doc} if doc else {}


def _prepare_out(out: Path | None, inputs: Iterable[Path], names: Iterable[str]
                 ) -> OutDir | None:
    if out is None:
        return None
    from aeroride_cli.report.files import prepare_out_dir

    return prepare_out_dir(out, inputs, names)


def _emit(fmt: OutputFormat, df: pd.DataFrame, doc: Callable[[], dict[str, Any]]) -> None:
    """Print a table-shaped result to stdout in the chosen format."""
    from aeroride_cli.report import tables

    if fmt is OutputFormat.json:
        text = tables.to_json(doc())
    elif fmt is OutputFormat.csv:
        text = tables.to_csv(df)
    else:
        text = tables.to_text(df)
    typer.echo(text, nl=False)


def _save_figure(out: OutDir, name: str, make: Callable[[], Figure]) -> None:
    from aeroride_cli.report.plots import figure_png

    out.write(name, figure_png(make()))


def _write_outputs(out: OutDir, files: dict[str, str | bytes | Callable[[], Figure]]) -> None:
    """Render every file (tables as text, figures as PNG) first, then write them all or
    none (:meth:`~aeroride_cli.report.files.OutDir.write_all`): a failure anywhere
    leaves the earlier results in ``out`` as they were."""
    from aeroride_cli.report.plots import figure_png

    rendered = {name: data if isinstance(data, str | bytes) else figure_png(data())
                for name, data in files.items()}
    out.write_all(rendered)


def _report_written(out: OutDir | None) -> None:
    if out is not None and out.written:
        names = ", ".join(p.name for p in out.written)
        _info(f"wrote {names} to {out.path}")


def _status_warnings(speed: Any, status: Any) -> list[str]:
    """Warn on stderr about the failures of a ``status`` column; the warnings."""
    from aeroride_cli.report.tables import status_warnings

    out = status_warnings(speed, status)
    for w in out:
        _warn(w)
    return out


# ---------------------------------------------------------------------------------------
# commands


@app.callback(invoke_without_command=True)
def _root(
    ctx: typer.Context,
    version: Annotated[bool, typer.Option("--version", help="Print the version and exit.",
                                          is_eager=True)] = False,
) -> None:
    """Pitch moment index (PMI) of high-downforce race cars."""
    if version:
        typer.echo(f"aeroride {__version__}")
        raise typer.Exit(0)
    if ctx.invoked_subcommand is None:
        typer.echo(ctx.get_help())
        raise typer.Exit(0)


@app.command()
@_handle_errors
def trim(
    car: CarArg = None,
    fmt: FormatOpt = OutputFormat.table,
    out: OutOpt = None,
    speed_step: SpeedStepOpt = 2.5,
    max_speed: MaxSpeedOpt = 235.0,
    band: BandOpt = (0.1, 60.0),
    road_class: RoadClassOpt = None,
) -> None:
    """Quasi-static trim vs speed: ride heights, deflections, aero coefficients (Fig. 4-5).

    --band and --road-class are accepted for uniformity and do not change the trim.
    """
    settings = _settings(speed_step, max_speed, band, road_class)
    path, car_, found = _load_car_checked(car)
    outdir = _prepare_out(out, [path], ["trim.csv", "trim_ride_heights.png", "trim_aero.png"])

    from aeroride_cli import analysis
    from aeroride_cli.report import tables

    result = analysis.trim_sweep(car_, settings)
    df = tables.trim_table(result, corners=car_.front.corners)
    found += _status_warnings(result.speed, df["status"].to_numpy())
    measured = _measured(car_, result.speed, result.ride_height_front, result.ride_height_rear,
                         found)
    if outdir is not None:
        from aeroride_cli.report import plots

        _write_outputs(outdir, {
            "trim.csv": tables.to_csv(df),
            "trim_ride_heights.png": lambda: plots.trim_ride_heights_figure(result, car_.name),
            "trim_aero.png": lambda: plots.trim_aero_figure(result, car_.name),
        })
    _emit(fmt, df, lambda: {**tables.table_dict(df, car_.name, settings, setup=str(path),
                                                warnings=found), **measured})
    _report_written(outdir)


@app.command()
@_handle_errors
def modes(
    car: CarArg = None,
    fmt: FormatOpt = OutputFormat.table,
    out: OutOpt = None,
    speed_step: SpeedStepOpt = 2.5,
    max_speed: MaxSpeedOpt = 235.0,
    band: BandOpt = (0.1, 60.0),
    road_class: RoadClassOpt = None,
) -> None:
    """Natural frequency, damping ratio and stability of the four modes vs speed (Fig. 7-8).

    One row per speed and mode (front_end_bounce, rear_end_bounce, front_hop, rear_hop).
    --band and --road-class are accepted for uniformity and do not change the modes.
    """
    settings = _settings(speed_step, max_speed, band, road_class)
    path, car_, found = _load_car_checked(car)
    outdir = _prepare_out(out, [path], ["modes.csv", "modes_frequency_damping.png",
                                        "modes_eigenvalues.png"])

    from aeroride_cli import analysis
    from aeroride_cli.report import tables

    result = analysis.modes(car_, settings)
    df = tables.modes_table(result)
    found += _status_warnings(df["speed_kmh"].to_numpy() / KMH, df["status"].to_numpy())
    if outdir is not None:
        from aeroride_cli.report import plots

        _write_outputs(outdir, {
            "modes.csv": tables.to_csv(df),
            "modes_frequency_damping.png":
                lambda: plots.modes_frequency_damping_figure(result, car_.name),
            "modes_eigenvalues.png": lambda: plots.modes_eigenvalues_figure(result, car_.name),
        })
    _emit(fmt, df, lambda: tables.table_dict(df, car_.name, settings, setup=str(path),
                                             warnings=found))
    _report_written(outdir)


@app.command()
@_handle_errors
def response(
    car: CarArg = None,
    speed: Annotated[list[float] | None, typer.Option(
        "--speed", metavar="KMH", show_default=False,
        help="Speed [km/h]; repeat for several (required).")] = None,
    fmt: FormatOpt = OutputFormat.table,
    out: OutOpt = None,
    speed_step: SpeedStepOpt = 2.5,
    max_speed: MaxSpeedOpt = 235.0,
    band: BandOpt = (0.1, 60.0),
    road_class: RoadClassOpt = None,
) -> None:
    """Frequency response magnitudes per metre of road at given speeds (Fig. 6, 10).

    Columns: frequency_hz, then one magnitude per output per metre of road input
    (e.g. pitch_moment_nm_per_m, ride_height_front_mm_per_m). With several --speed a
    leading speed_kmh column is added (long form). --band sets the frequency range;
    --speed-step the grid the trim is continued along; --road-class is unused.
    """
    settings = _settings(speed_step, max_speed, band, road_class)
    if not speed:
        raise InputError("give at least one speed, e.g. --speed 150", key="--speed")
    speeds_kmh = [_finite_positive(s, "--speed", "km/h") for s in speed]
    if max(speeds_kmh) / settings.speed_step / KMH > MAX_GRID_SPEEDS:
        raise InputError(f"too high: {max(speeds_kmh):g} km/h in steps of "
                         f"{settings.speed_step * KMH:g} km/h gives more than "
                         f"{MAX_GRID_SPEEDS} speeds to trim", key="--speed")
    path, car_, found = _load_car_checked(car)
    outdir = _prepare_out(out, [path], ["response.csv", "response_gain.png"])

    import numpy as np

    from aeroride_cli import analysis
    from aeroride_cli.report import tables

    v = np.array(speeds_kmh) / KMH
    result = analysis.response(car_, v, settings)
    df = tables.response_table(result)
    per_speed = df["status"].to_numpy()[::result.frequency.size]
    found += _status_warnings(result.speed, per_speed)
    if outdir is not None:
        from aeroride_cli.report import plots

        family = result
        if len(speeds_kmh) == 1:
            fam = sorted(set(plots.FAMILY_SPEEDS_KMH) | {speeds_kmh[0]})
            family = analysis.response(car_, np.array(fam) / KMH, settings,
                                       frequency=result.frequency)
        _write_outputs(outdir, {
            "response.csv": tables.to_csv(df),
            "response_gain.png": lambda: plots.response_gain_figure(
                family, highlight=speeds_kmh if len(speeds_kmh) == 1 else (), car=car_.name),
        })
    _emit(fmt, df, lambda: tables.table_dict(df, car_.name, settings, setup=str(path),
                                             speeds_kmh=speeds_kmh, warnings=found))
    _report_written(outdir)


_SCHEDULER = re.compile(r"^(tcp|tls)://[^\s:/]+:\d{1,5}$")


@app.command()
@_handle_errors
def pmi(
    car: CarArg = None,
    track: Annotated[str, typer.Option(
        "--track", "-t", metavar="T",
        help="Bundled track name (circuit1..circuit4) or a track YAML file.")] = "circuit1",
    baseline: Annotated[str | None, typer.Option(
        "--baseline", metavar="CAR2", show_default=False,
        help="Setup to normalise to: adds pmi_normalised and abi_normalised.")] = None,
    jobs: Annotated[int, typer.Option(
        "--jobs", "-j", metavar="N",
        help=f"Worker processes; 0 = auto (in process below {AUTO_PARALLEL_SPEEDS} "
             "analysis speeds, else all cores); 1 = in process.")] = 0,
    backend: Annotated[Backend | None, typer.Option(
        "--backend", case_sensitive=False, show_default=False,
        help="Parallel engine: loky (default) or dask (pip install 'aeroride[dask]').")] = None,
    scheduler: Annotated[str | None, typer.Option(
        "--scheduler", metavar="tcp://HOST:PORT", show_default=False,
        help="dask.distributed scheduler to run on (implies --backend dask).")] = None,
    fail_above: Annotated[float | None, typer.Option(
        "--fail-above", metavar="X", show_default=False,
        help="Exit with status 3 when the PMI (with --baseline: the normalised PMI) is "
             "above X or the index is incomplete; the result is still printed and "
             "written.")] = None,
    fmt: FormatOpt = OutputFormat.table,
    out: OutOpt = None,
    speed_step: SpeedStepOpt = 2.5,
    max_speed: MaxSpeedOpt = 235.0,
    band: BandOpt = (0.1, 60.0),
    road_class: RoadClassOpt = None,
) -> None:
    """Pitch moment index (PMI) and aerobalance index (ABI) of a car on a track (Fig. 9-11).

    PMI in N^2 m^2 m/s, ABI in m/s (SI, as the paper). The index at half the speed step
    is reported beside it; unstable, floor-contact and excluded speeds are flagged. An
    index with an excluded speed is incomplete: complete false, pmi and abi null, the
    integrals over the evaluated speeds as pmi_partial and abi_partial.
    """
    settings = _settings(speed_step, max_speed, band, road_class)
    if jobs < -1:
        raise InputError(f"must be 0 (auto), -1 (all cores) or a positive count, got {jobs}",
                         key="--jobs")
    if scheduler is not None:
        if not _SCHEDULER.match(scheduler):
            raise InputError(f"must look like tcp://HOST:PORT, got {scheduler!r}",
                             key="--scheduler")
        if backend is Backend.loky:
            raise InputError("needs --backend dask", key="--scheduler")
        backend = Backend.dask
    engine = (backend or Backend.loky).value
    if fail_above is not None and not math.isfinite(fail_above):
        raise InputError(f"must be a finite number, got {fail_above:g}", key="--fail-above")

    path, car_, found = _load_car_checked(car)
    track_path, track_ = _load_track(track)
    inputs = [path, track_path]
    base: Car | None = None
    if baseline is not None:
        base_path, base, base_found = _load_car_checked(baseline, "--baseline", "baseline ")
        found += base_found
        inputs.append(base_path)
    outdir = _prepare_out(out, inputs, ["pmi.json", "pmi_variance_density.csv",
                                        "pmi_variance_density.png", "pmi_road_holding.png"]
                          + (["pmi_time_at_speed.png"] if track_.speed_trace else []))

    from aeroride_cli import analysis
    from aeroride_cli.report import tables
    from aeroride_cli.sweep import variance_density_parallel

    n_speeds = analysis.analysis_speeds(settings, (track_,), half_step=True,
                                        full_grid=outdir is not None).size
    n_jobs = jobs
    if jobs == 0 and engine == "loky":
        n_jobs = 1 if n_speeds * (2 if base is not None else 1) < AUTO_PARALLEL_SPEEDS else -1

    def density(c: Car) -> analysis.VarianceDensity:
        # The whole 0-max speed grid only for the plot and CSV of --out.
        return variance_density_parallel(c, settings, (track_,), n_jobs=n_jobs, backend=engine,
                                         scheduler=scheduler, full_grid=outdir is not None)

    vd = density(car_)
    result = analysis.index_from_density(vd, track_, settings.road_class)
    _require_index(result, "")
    weighted = analysis.time_weighted_index(vd, track_, settings.road_class)
    vd_base = None
    if base is not None:
        vd_base = density(base)
        base_result = analysis.index_from_density(vd_base, track_, settings.road_class)
        _require_index(base_result, "baseline ")
        _require_complete_baseline(base_result)
        result = analysis.normalise(result, base_result)
        if result.complete and result.pmi_normalised is None:
            found.append("pmi_normalised is null: the baseline PMI is zero")
            _warn(found[-1])

    in_range = (vd.speed >= track_.speed_min - 1e-9) & (vd.speed <= track_.speed_max + 1e-9)
    measured = _measured(car_, vd.speed[in_range], vd.trim_ride_height_front[in_range],
                         vd.trim_ride_height_rear[in_range], found)
    doc = tables.pmi_dict(result, settings, setup=str(path), track_file=str(track_path),
                          baseline=base.name if base is not None else None, warnings=found)
    doc.update(measured)
    if weighted is not None:
        doc.update(_time_weighted_doc(result, base is not None))
    for w in doc["warnings"][len(found):]:
        _warn(w)
    if outdir is not None:
        from aeroride_cli.report import plots, roadholding_plots

        files: dict[str, Any] = {
            "pmi.json": tables.to_json(doc),
            "pmi_variance_density.csv": tables.to_csv(tables.variance_density_table(vd, result)),
            "pmi_variance_density.png":
                lambda: plots.pmi_variance_density_figure(vd, result, vd_base),
            "pmi_road_holding.png":
                lambda: roadholding_plots.road_holding_density_figure(vd, result, vd_base),
        }
        if weighted is not None:
            from aeroride_cli.report.trace_plots import time_at_speed_figure

            files["pmi_time_at_speed.png"] = lambda: time_at_speed_figure(result, weighted)
        _write_outputs(outdir, files)
    if fmt is OutputFormat.json:
        typer.echo(tables.to_json(doc), nl=False)
    elif fmt is OutputFormat.csv:
        summary = tables.pmi_summary_table(doc)
        for key in (*TIME_WEIGHTED_KEYS, *(f"{k}_normalised" for k in TIME_WEIGHTED_KEYS)):
            if key in doc:
                summary[key] = math.nan if doc[key] is None else doc[key]
        typer.echo(tables.to_csv(summary), nl=False)
    else:
        typer.echo(tables.pmi_summary_text(doc), nl=False)
    _report_written(outdir)
    if fail_above is not None:
        gated = result.pmi_normalised if base is not None else result.pmi
        what = "normalised PMI" if base is not None else "PMI"
        if not result.complete:
            from aeroride_cli.analysis import excluded_text

            raise GateError(f"--fail-above {fail_above:g} fails: the index of "
                            f"{result.car!r} on {result.track!r} is incomplete "
                            f"({excluded_text(result.excluded_speeds, result.step)}), so "
                            f"there is no {what} to pass the gate")
        if gated is None or not math.isfinite(gated):
            raise ComputationError(f"cannot apply --fail-above: the {what} is undefined "
                                   "(the baseline PMI is zero)")
        if gated > fail_above:
            raise GateError(f"{what} {gated:.6g} is above --fail-above {fail_above:g}")


#: Keys of ``pmi`` with a track's logged lap (docs/model.md).
TIME_WEIGHTED_KEYS = ("pmi_time_weighted", "abi_time_weighted",
                      "cpl_variation_front_time_weighted", "cpl_variation_rear_time_weighted")


def _time_weighted_doc(result: Any, normalised: bool) -> dict[str, Any]:
    """JSON keys of the time-weighted indices of an index with a logged lap: null when
    the index is incomplete (a weighted speed without a valid result makes it so; its
    warnings say which); with a baseline their ``*_normalised`` ratios too."""
    out: dict[str, Any] = {k: result.metric(k) for k in TIME_WEIGHTED_KEYS}
    if normalised:
        out.update({f"{k}_normalised": result.metric(f"{k}_normalised")
                    for k in TIME_WEIGHTED_KEYS})
    out["lap_time_s"] = result.lap_time
    return out


def _require_index(result: Any, which: str) -> None:
    """A ComputationError when the index has no value (fewer than two valid speeds)."""
    if math.isfinite(result.pmi_partial):
        return
    from aeroride_cli.analysis import excluded_text

    why = excluded_text(result.excluded_speeds, result.step)
    raise ComputationError(
        f"no {which}PMI for {result.car!r} on {result.track!r}: fewer than two valid speeds "
        f"in {result.speed_min * KMH:g}-{result.speed_max * KMH:g} km/h"
        + (f" ({why})" if why else ""))


def _require_complete_baseline(base: Any) -> None:
    """A ComputationError when the baseline's index is incomplete: no normalised value can
    be given."""
    if base.complete:
        return
    from aeroride_cli.analysis import excluded_text

    raise ComputationError(
        f"the baseline {base.car!r} has no complete index on {base.track!r} "
        f"({excluded_text(base.excluded_speeds, base.step)}; coverage "
        f"{base.coverage * 100:.1f} %), so no normalised value can be given")


def main() -> None:
    """Entry point of the ``aeroride`` console script."""
    app(prog_name="aeroride")


from aeroride_cli import cli_sweep  # noqa: E402

cli_sweep.register(app)

from aeroride_cli import cli_paper  # noqa: E402

cli_paper.register(app)

from aeroride_cli import cli_rig  # noqa: E402

cli_rig.register(app)

from aeroride_cli import cli_fit  # noqa: E402

cli_fit.register(app)

from aeroride_cli import cli_optimise  # noqa: E402

cli_optimise.register(app)

from aeroride_cli import cli_simulate  # noqa: E402

cli_simulate.register(app)

from aeroride_cli import cli_report  # noqa: E402

cli_report.register(app)
