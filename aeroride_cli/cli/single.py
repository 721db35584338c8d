"""The one-car commands ``trim``, ``modes``, ``response`` and ``pmi``.

Each parses its options, calls :mod:`aeroride_cli.analysis`, and prints and saves the
result through :mod:`aeroride_cli.cli.common`; see ``docs/cli.md``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Annotated, Any

import typer

from aeroride_cli.cli import common as c
from aeroride_cli.cli.common import (
    AUTO_PARALLEL_SPEEDS,
    KMH,
    MAX_GRID_SPEEDS,
    Backend,
    BandOpt,
    CarArg,
    FormatOpt,
    MaxSpeedOpt,
    OutOpt,
    OutputFormat,
    RoadClassOpt,
    SpeedStepOpt,
)
from aeroride_cli.errors import ComputationError, GateError, InputError

if TYPE_CHECKING:
    from aeroride_cli.model.car import Car

__all__ = ["TIME_WEIGHTED_KEYS", "modes", "pmi", "register", "response", "trim"]


def register(app: typer.Typer) -> None:
    """Add ``trim``, ``modes``, ``response`` and ``pmi`` to ``app`` (the ``aeroride`` app)."""
    for command in (trim, modes, response, pmi):
        app.command()(command)


@c.handle_errors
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
    settings = c.settings(speed_step, max_speed, band, road_class)
    path, car_, found = c.load_car_checked(car)
    outdir = c.prepare_out(out, [path], ["trim.csv", "trim_ride_heights.png", "trim_aero.png"])

    from aeroride_cli import analysis
    from aeroride_cli.report import tables

    result = analysis.trim_sweep(car_, settings)
    df = tables.trim_table(result, corners=car_.front.corners)
    found += c.status_warnings(result.speed, df["status"].to_numpy())
    measured = c.measured(car_, result.speed, result.ride_height_front, result.ride_height_rear,
                         found)
    if outdir is not None:
        from aeroride_cli.report import plots

        c.write_outputs(outdir, {
            "trim.csv": tables.to_csv(df),
            "trim_ride_heights.png": lambda: plots.trim_ride_heights_figure(result, car_.name),
            "trim_aero.png": lambda: plots.trim_aero_figure(result, car_.name),
        })
    c.emit(fmt, df, lambda: {**tables.table_dict(df, car_.name, settings, setup=str(path),
                                                warnings=found), **measured})
    c.report_written(outdir)


@c.handle_errors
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
    settings = c.settings(speed_step, max_speed, band, road_class)
    path, car_, found = c.load_car_checked(car)
    outdir = c.prepare_out(out, [path], ["modes.csv", "modes_frequency_damping.png",
                                        "modes_eigenvalues.png"])

    from aeroride_cli import analysis
    from aeroride_cli.report import tables

    result = analysis.modes(car_, settings)
    df = tables.modes_table(result)
    found += c.status_warnings(df["speed_kmh"].to_numpy() / KMH, df["status"].to_numpy())
    if outdir is not None:
        from aeroride_cli.report import plots

        c.write_outputs(outdir, {
            "modes.csv": tables.to_csv(df),
            "modes_frequency_damping.png":
                lambda: plots.modes_frequency_damping_figure(result, car_.name),
            "modes_eigenvalues.png": lambda: plots.modes_eigenvalues_figure(result, car_.name),
        })
    c.emit(fmt, df, lambda: tables.table_dict(df, car_.name, settings, setup=str(path),
                                             warnings=found))
    c.report_written(outdir)


@c.handle_errors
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
    settings = c.settings(speed_step, max_speed, band, road_class)
    if not speed:
        raise InputError("give at least one speed, e.g. --speed 150", key="--speed")
    speeds_kmh = [c.finite_positive(s, "--speed", "km/h") for s in speed]
    if max(speeds_kmh) / settings.speed_step / KMH > MAX_GRID_SPEEDS:
        raise InputError(f"too high: {max(speeds_kmh):g} km/h in steps of "
                         f"{settings.speed_step * KMH:g} km/h gives more than "
                         f"{MAX_GRID_SPEEDS} speeds to trim", key="--speed")
    path, car_, found = c.load_car_checked(car)
    outdir = c.prepare_out(out, [path], ["response.csv", "response_gain.png"])

    import numpy as np

    from aeroride_cli import analysis
    from aeroride_cli.report import tables

    v = np.array(speeds_kmh) / KMH
    result = analysis.response(car_, v, settings)
    df = tables.response_table(result)
    per_speed = df["status"].to_numpy()[::result.frequency.size]
    found += c.status_warnings(result.speed, per_speed)
    if outdir is not None:
        from aeroride_cli.report import plots

        family = result
        if len(speeds_kmh) == 1:
            fam = sorted(set(plots.FAMILY_SPEEDS_KMH) | {speeds_kmh[0]})
            family = analysis.response(car_, np.array(fam) / KMH, settings,
                                       frequency=result.frequency)
        c.write_outputs(outdir, {
            "response.csv": tables.to_csv(df),
            "response_gain.png": lambda: plots.response_gain_figure(
                family, highlight=speeds_kmh if len(speeds_kmh) == 1 else (), car=car_.name),
        })
    c.emit(fmt, df, lambda: tables.table_dict(df, car_.name, settings, setup=str(path),
                                             speeds_kmh=speeds_kmh, warnings=found))
    c.report_written(outdir)


@c.handle_errors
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
    settings = c.settings(speed_step, max_speed, band, road_class)
    if jobs < -1:
        raise InputError(f"must be 0 (auto), -1 (all cores) or a positive count, got {jobs}",
                         key="--jobs")
    if scheduler is not None:
        if not c.SCHEDULER.match(scheduler):
            raise InputError(f"must look like tcp://HOST:PORT, got {scheduler!r}",
                             key="--scheduler")
        if backend is Backend.loky:
            raise InputError("needs --backend dask", key="--scheduler")
        backend = Backend.dask
    engine = (backend or Backend.loky).value
    if fail_above is not None and not math.isfinite(fail_above):
        raise InputError(f"must be a finite number, got {fail_above:g}", key="--fail-above")

    path, car_, found = c.load_car_checked(car)
    track_path, track_ = c.load_track(track)
    inputs = [path, track_path]
    base: Car | None = None
    if baseline is not None:
        base_path, base, base_found = c.load_car_checked(baseline, "--baseline", "baseline ")
        found += base_found
        inputs.append(base_path)
    outdir = c.prepare_out(out, inputs, ["pmi.json", "pmi_variance_density.csv",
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

    def density(one: Car) -> analysis.VarianceDensity:
        # The whole 0-max speed grid only for the plot and CSV of --out.
        return variance_density_parallel(one, settings, (track_,), n_jobs=n_jobs, backend=engine,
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
            c.warn(found[-1])

    in_range = (vd.speed >= track_.speed_min - 1e-9) & (vd.speed <= track_.speed_max + 1e-9)
    measured = c.measured(car_, vd.speed[in_range], vd.trim_ride_height_front[in_range],
                         vd.trim_ride_height_rear[in_range], found)
    doc = tables.pmi_dict(result, settings, setup=str(path), track_file=str(track_path),
                          baseline=base.name if base is not None else None, warnings=found)
    doc.update(measured)
    if weighted is not None:
        doc.update(_time_weighted_doc(result, base is not None))
    for w in doc["warnings"][len(found):]:
        c.warn(w)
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
        c.write_outputs(outdir, files)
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
    c.report_written(outdir)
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
