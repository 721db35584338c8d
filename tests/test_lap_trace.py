"""Logged lap speed traces: time at speed and the time-weighted PMI and ABI.

References: the lap-weighting rule of the model (each interval's duration goes to the
grid speed nearest its mean speed, ties to the lower) worked by hand on small traces,
a per-interval loop with its own rounding and the variance density evaluated at each
speed on its own (analysis.variance_density_at), and a constant-speed lap whose
weighted value is the density at that one speed.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from aeroride_cli.analysis import variance_density_at
from aeroride_cli.cli import app
from aeroride_cli.errors import InputError
from aeroride_cli.io import bundled_tracks_dir, load_setup, load_track, resolve_setup
from aeroride_cli.model.car import Settings
from aeroride_cli.model.index import time_weights
from aeroride_cli.model.road import road_class_gd0
from tests.outputs import read_csv, strict_json

runner = CliRunner()
FAST = ["--speed-step", "10"]


def test_time_weights_by_hand() -> None:
    """Step 1 m/s. Intervals (duration, mean speed): (1, 0.5) tie -> 0; (2, 1.5) tie -> 1;
    (1, 2.25) -> 2; (0.5, 2.75) -> 3; (1.5, 2.0) -> 2. Lap 6 s."""
    t = [0.0, 1.0, 3.0, 4.0, 4.5, 6.0]
    v = [0.0, 1.0, 2.0, 2.5, 3.0, 1.0]
    grid, frac = time_weights(t, v, 1.0)
    np.testing.assert_array_equal(grid, [0.0, 1.0, 2.0, 3.0])
    np.testing.assert_allclose(frac, np.array([1.0, 2.0, 2.5, 0.5]) / 6.0, rtol=1e-15)


def test_time_weights_tie_in_kmh_goes_to_the_lower_speed() -> None:
    """100 and 102.5 km/h average 101.25 km/h: halfway between the 100 and 102.5 km/h grid
    speeds of a 2.5 km/h step (in m/s the quotient is not exactly .5): 100 km/h."""
    grid, frac = time_weights([0.0, 1.0], [100 / 3.6, 102.5 / 3.6], 2.5 / 3.6)
    assert grid * 3.6 == pytest.approx([100.0]) and frac.tolist() == [1.0]
    grid, _ = time_weights([0.0, 1.0], [100 / 3.6, 102.6 / 3.6], 2.5 / 3.6)
    assert grid * 3.6 == pytest.approx([102.5])


def write_track(tmp_path: Path, rows: list[tuple[float, float]], extra: str = "",
                header: str = "time_s,speed_kmh", name: str = "lap.yaml",
                trace: str = "lap.csv") -> Path:
    (tmp_path / "lap.csv").write_text(header + "\n" + "".join(f"{a},{b}\n" for a, b in rows))
    p = tmp_path / name
    p.write_text(f"name: test lap\nspeed_trace: {trace}\n{extra}")
    return p


def _pmi(*args: str) -> dict[str, Any]:
    res = runner.invoke(app, ["pmi", *args, "-f", "json"])
    assert res.exit_code == 0, res.output
    return strict_json(res.stdout)  # type: ignore[no-any-return]


def test_time_weighted_pmi_equals_a_per_interval_sum(tmp_path: Path) -> None:
    """pmi_time_weighted / abi_time_weighted of a 9-sample trace equal
    sum_k dt_k sigma^2(V_k) / T, with V_k chosen per interval by comparing the two
    neighbouring grid speeds and sigma^2 from variance_density_at at V_k alone."""
    rows = [(0.0, 80.0), (1.5, 97.0), (2.0, 131.0), (4.0, 150.0), (5.5, 175.0), (6.0, 199.0),
            (7.5, 160.0), (9.0, 118.0), (10.0, 85.0)]
    track = write_track(tmp_path, rows)
    doc = _pmi("--track", str(track), *FAST)
    assert doc["speed_range_kmh"] == pytest.approx([80.0, 199.0])
    step = 10.0
    car = load_setup(resolve_setup(None))
    gd0 = road_class_gd0("C")
    total_pm = total_ab = 0.0
    for (t0, v0), (t1, v1) in zip(rows, rows[1:], strict=False):
        mean = (v0 + v1) / 2
        lo = step * np.floor(mean / step)
        pick = lo if mean - lo <= lo + step - mean else lo + step
        vd = variance_density_at(car, Settings(speed_step=step / 3.6), np.array([pick / 3.6]))
        total_pm += (t1 - t0) * vd.pitch_moment[0] * gd0
        total_ab += (t1 - t0) * vd.aerobalance[0] * gd0
    assert doc["pmi_time_weighted"] == pytest.approx(total_pm / 10.0, rel=1e-12)
    assert doc["abi_time_weighted"] == pytest.approx(total_ab / 10.0, rel=1e-12)
    assert doc["lap_time_s"] == 10.0


def test_constant_speed_lap_weights_one_speed(tmp_path: Path) -> None:
    """A lap at a constant 150 km/h: the time-weighted value is sigma^2 at 150 km/h,
    the value of the variance density row at that speed; the explicit speed_range stays."""
    track = write_track(tmp_path, [(0.0, 150.0), (30.0, 150.0), (60.0, 150.0)],
                        "speed_range: [60, 200]\n")
    doc = _pmi("--track", str(track), *FAST)
    assert doc["speed_range_kmh"] == [60.0, 200.0]
    row = next(r for r in doc["variance_density"] if r["speed_kmh"] == 150.0)
    assert doc["pmi_time_weighted"] == pytest.approx(row["pitch_moment_var"], rel=1e-12)
    assert doc["abi_time_weighted"] == pytest.approx(row["aerobalance_var"], rel=1e-12)


def test_logger_export_mapping_with_units(tmp_path: Path) -> None:
    """{file, time_column, speed_column, speed_unit}: m/s and mph give the same track as
    the km/h file."""
    kmh = [(0.0, 90.0), (2.0, 180.0), (4.0, 120.0)]
    # 1 km/h = 1/3.6 m/s = 1000/1609.344 mph (international mile).
    for unit, factor in (("m/s", 1 / 3.6), ("mph", 1000 / 1609.344)):
        rows = [(t, v * factor) for t, v in kmh]
        (tmp_path / "log.csv").write_text("Time,GPS Speed\n" + "".join(f"{a},{b!r}\n"
                                                                     for a, b in rows))
        p = tmp_path / "t.yaml"
        p.write_text("speed_trace: {file: log.csv, time_column: Time, speed_column: GPS Speed, "
                     f"speed_unit: {unit}}}\n")
        tr = load_track(p)
        assert tr.speed_min * 3.6 == pytest.approx(90.0, rel=1e-12)
        assert tr.speed_max * 3.6 == pytest.approx(180.0, rel=1e-12)
        assert tr.speed_trace is not None and tr.speed_trace.time == (0.0, 2.0, 4.0)


@pytest.mark.parametrize(("rows", "header", "expect"), [
    ([(0, 100), (1, 120), (1, 130)], "time_s,speed_kmh",
     "row 4, column time_s: time does not increase"),
    ([(0, 100), (1, -3), (2, 130)], "time_s,speed_kmh", "row 3, column speed_kmh: expected a "
                                                         "speed >= 0"),
    ([(0, 100), (1, "nan"), (2, 130)], "time_s,speed_kmh", "row 3, column speed_kmh: expected "
                                                            "a finite number"),
    ([(0, 100), (1, 120)], "time_s,speed", "missing column speed_kmh"),
    ([(0, 100)], "time_s,speed_kmh", "at least 2 samples"),
])
def test_bad_traces_exit_2_naming_file_row_and_column(tmp_path: Path, rows: Any, header: str,
                                                      expect: str) -> None:
    track = write_track(tmp_path, rows, header=header)
    res = runner.invoke(app, ["pmi", "--track", str(track), *FAST])
    assert res.exit_code == 2, res.output
    assert str(track) in res.stderr and "lap.csv" in res.stderr and expect in res.stderr
    assert "Traceback" not in res.output


@pytest.mark.parametrize(("spec", "expect"), [
    ("{file: lap.csv, speed_unit: knots}", "speed_trace.speed_unit: expected one of"),
    ("{file: lap.csv, colour: red}", "speed_trace.colour: unknown key"),
    ("{time_column: t}", "speed_trace.file: required key is missing"),
    ("[1, 2]", "speed_trace: expected a CSV path or a mapping"),
    ("none.csv", "file not found"),
])
def test_bad_trace_keys(tmp_path: Path, spec: str, expect: str) -> None:
    write_track(tmp_path, [(0, 100), (1, 120)])
    p = tmp_path / "t.yaml"
    p.write_text(f"speed_trace: {spec}\n")
    with pytest.raises(InputError) as exc:
        load_track(p)
    assert expect in str(exc.value) and str(p) in str(exc.value)


def test_bundled_example_lap_is_marked_synthetic_and_reports_everywhere(tmp_path: Path) -> None:
    """tracks/example-lap.yaml says the trace is synthetic; pmi's JSON, CSV and table
    carry the time-weighted indices and --out writes the time-at-speed plot."""
    for f in ("example-lap.yaml", "example-lap-trace.csv"):
        assert "SYNTHETIC" in (bundled_tracks_dir() / f).read_text().upper()
    doc = _pmi("--track", "example-lap", *FAST, "-o", str(tmp_path / "o"))
    assert doc["pmi_time_weighted"] > 0 and doc["abi_time_weighted"] > 0
    assert (tmp_path / "o" / "pmi_time_at_speed.png").read_bytes()[:4] == b"\x89PNG"
    res = runner.invoke(app, ["pmi", "--track", "example-lap", *FAST, "-f", "csv"])
    row = read_csv(res.stdout)[0]
    assert float(row["pmi_time_weighted"]) == pytest.approx(doc["pmi_time_weighted"], rel=1e-9)
    res = runner.invoke(app, ["pmi", "--track", "example-lap", *FAST])
    assert "PMI time-weighted" in res.stdout
    # A track without a trace has no time-weighted keys.
    assert "pmi_time_weighted" not in _pmi("--track", "circuit1", *FAST)
