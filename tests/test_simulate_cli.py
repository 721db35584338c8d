"""Wiring of ``aeroride simulate`` (Typer CliRunner): JSON keys, CSV rows, files, exit
statuses. Short records keep the tests fast; the physics is in tests/model/test_simulate.py."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest
from typer.testing import CliRunner

from aeroride_cli.cli import app
from aeroride_cli.model.linearise import OUTPUTS
from tests.outputs import read_csv, strict_json

runner = CliRunner()

# f3_like of tests/cars.py as a setup file (mm, N/mm, per corner).
F3_LIKE = textwrap.dedent("""\
    name: f3 like
    sprung_mass: 500
    pitch_inertia: 560
    wheelbase: 2800
    cg_to_front_axle: 1620
    static_ride_height: {front: 20, rear: 36}
    front:
      unsprung_mass: 14
      tyre_rate: 130
      spring_rate: 140
      motion_ratio: 1.0
      damping: 3000
      bump_stop: {gap: 0, coefficients: [300, 30, 0, 0]}
    rear:
      unsprung_mass: 16
      tyre_rate: 150
      spring_rate: 160
      motion_ratio: 1.0
      damping: 3000
      bump_stop: {gap: 6, coefficients: [400, 40, 0, 0]}
    aero:
      reference_area: 1.0
      cz: {c0: 2.8, hf: -0.02, hr: 0.02, hr2: -0.0005}
      cm: {c0: -1.6, hf: 0.015, hr: -0.01, hr2: 0.0002}
    """)


@pytest.fixture
def setup_file(tmp_path: Path) -> Path:
    p = tmp_path / "f3like.yaml"
    p.write_text(F3_LIKE)
    return p


def run(*args: str):
    return runner.invoke(app, ["simulate", *args])


def test_json_keys_and_outputs(setup_file: Path):
    r = run(str(setup_file), "--speed", "60", "--duration", "3", "--road-class", "D",
            "--seed", "2", "--format", "json")
    assert r.exit_code == 0, r.output
    doc = strict_json(r.stdout)
    for key in ("car", "speed_kmh", "duration_s", "road_class", "seed", "band_hz", "outputs",
                "bump_stop_contact_fraction", "tyre_lift_fraction", "floor_strike_fraction",
                "rows", "settle_s", "step_s", "method"):
        assert key in doc, key
    assert doc["road_class"] == "D" and doc["seed"] == 2 and doc["speed_kmh"] == 60
    assert set(doc["outputs"]) == set(OUTPUTS)
    pm = doc["outputs"]["pitch_moment"]
    assert pm["ratio"] == pytest.approx(pm["simulated_var"] / pm["linear_var"])
    assert doc["tyre_lift_fraction"] > 0      # class D at 60 km/h lifts a tyre
    assert 0 <= doc["floor_strike_fraction"] <= 1
    assert len(doc["rows"]) == len(OUTPUTS)


def test_csv_one_row_per_output_and_determinism(setup_file: Path):
    args = [str(setup_file), "--speed", "80", "--duration", "2", "--road-class", "A",
            "--format", "csv", "--seed", "5"]
    a, b = run(*args), run(*args)
    assert a.exit_code == 0, a.output
    assert a.stdout == b.stdout
    rows = read_csv(a.stdout)
    assert [r["output"] for r in rows] == list(OUTPUTS)
    assert {"simulated_var", "linear_var", "ratio", "realisation_var"} <= set(rows[0])
    c = run(*args[:-1], "6")
    assert c.stdout != a.stdout


def test_table_and_out_files(setup_file: Path, tmp_path: Path):
    out = tmp_path / "sim"
    r = run(str(setup_file), "--speed", "80", "--duration", "1", "--road-class", "A",
            "--out", str(out))
    assert r.exit_code == 0, r.output
    assert "pitch_moment" in r.stdout and "floor_strike_fraction" in r.stdout
    for name in ("simulate.json", "simulate.csv", "simulate_time_history.csv",
                 "simulate_time_history.png", "simulate_variance.png"):
        assert (out / name).stat().st_size > 0, name
    hist = read_csv((out / "simulate_time_history.csv").read_text())
    assert {"time_s", "road_front_mm", "ride_height_front_mm", "ride_height_front_mm_linear",
            "pitch_moment_nm", "tyre_load_total_rear_n"} <= set(hist[0])
    assert float(hist[0]["time_s"]) == 0.0


@pytest.mark.parametrize("args, key", [
    (["--speed", "0"], "--speed"),
    (["--speed", "-10"], "--speed"),
    (["--speed", "100", "--duration", "-1"], "--duration"),
    (["--speed", "100", "--duration", "0"], "--duration"),
    (["--speed", "100", "--road-class", "Z"], "--road-class"),
    (["--speed", "100", "--band", "5", "1"], "--band"),
    (["--speed", "100", "--seed", "-1"], "--seed"),
    ([], "--speed"),
])
def test_bad_input_exit_2(args: list[str], key: str):
    r = run(*args)
    assert r.exit_code == 2, r.output
    assert key in r.stderr
    assert "Traceback" not in r.output


def test_divergence_exit_1():
    """A car that runs away at 150 km/h (even on class A): exit 1, one paragraph."""
    car = Path(__file__).parent / "data" / "runaway_car.yaml"
    r = run(str(car), "--speed", "150", "--duration", "2", "--road-class", "A")
    assert r.exit_code == 1
    assert "diverge" in r.stderr and "Traceback" not in r.output
