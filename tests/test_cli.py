"""Wiring of the ``aeroride`` command line (Typer ``CliRunner``).

These tests check the contract of docs/cli.md (command names, options,
columns, JSON keys, exit statuses), not the physics; most use ``--speed-step 10`` to
stay fast.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from aeroride_cli.cli import app
from aeroride_cli.io import load_setup, resolve_setup
from tests.outputs import read_csv, strict_json

FAST = ["--speed-step", "10"]

TRIM_COLUMNS = [
    "speed_kmh", "ride_height_front_mm", "ride_height_rear_mm", "tyre_deflection_front_mm",
    "tyre_deflection_rear_mm", "suspension_travel_front_mm", "suspension_travel_rear_mm",
    "cz", "cm", "aerobalance", "downforce_n", "pitch_moment_nm", "floor_contact",
]
MODES_COLUMNS = ["speed_kmh", "mode", "frequency_hz", "damping_ratio", "unstable"]
MODE_NAMES = {"front_end_bounce", "rear_end_bounce", "front_hop", "rear_hop"}
PMI_KEYS = {
    "car", "track", "speed_range_kmh", "road_class", "pmi", "abi", "pmi_half_step",
    "unstable_speeds_kmh", "floor_contact_speeds_kmh", "variance_density",
    "abi_half_step", "excluded_speeds_kmh", "damping_crossings_kmh", "grid_dependent",
    "warnings", "settings", "complete", "coverage", "pmi_partial", "abi_partial",
}

SETUP_YAML = textwrap.dedent("""\
    name: user car
    sprung_mass: 480
    pitch_inertia: 560
    wheelbase: 2800
    cg_to_front_axle: 1620
    static_ride_height:
      front: 20
      rear: 36
    front:
      unsprung_mass: 14
      tyre_rate: 130
      spring_rate: 140
      motion_ratio: 1.0
      damping: 3000
      bump_stop:
        gap: 0
        coefficients: [300, 30, 0, 0]
    rear:
      unsprung_mass: 16
      tyre_rate: 140
      spring_rate: 160
      motion_ratio: 1.0
      damping: 3500
      bump_stop:
        gap: 6
        coefficients: [300, 30, 0, 0]
    aero:
      reference_area: 1.0
      air_density: 1.225
      ride_height_reference: road
      cz:  {c0: 2.8, hf: -0.02, hr: 0.02, hf2: 0.0, hr2: -0.0005, hfhr: 0.0}
      cm:  {c0: -1.6, hf: 0.015, hr: -0.01, hf2: 0.0, hr2: 0.0002, hfhr: 0.0}
    """)

TRACK_YAML = textwrap.dedent("""\
    name: test track
    speed_range: [60, 200]
    road_class: B
    """)


@pytest.fixture
def runner() -> CliRunner:
    return CliRunner()


@pytest.fixture
def setup_file(tmp_path: Path) -> Path:
    path = tmp_path / "user-car.yaml"
    path.write_text(SETUP_YAML)
    return path


def run(runner: CliRunner, *args: str | Path, env: dict[str, str] | None = None) -> Any:
    return runner.invoke(app, [str(a) for a in args], env=env)


def header(text: str) -> list[str]:
    return text.splitlines()[0].split(",")


def assert_ok(result: Any) -> None:
    assert result.exit_code == 0, result.output
    assert "Traceback" not in result.output


def assert_bad(result: Any, code: int, *words: str) -> None:
    assert result.exit_code == code, result.output
    assert "Traceback" not in result.output
    for w in words:
        assert w in result.output, result.output


# ---------------------------------------------------------------------------------------
# help and import cost


def test_help_lists_commands(runner: CliRunner) -> None:
    result = run(runner, "--help")
    assert_ok(result)
    for cmd in ("trim", "modes", "response", "pmi"):
        assert cmd in result.stdout


@pytest.mark.parametrize("cmd", ["trim", "modes", "response", "pmi"])
def test_command_help(runner: CliRunner, cmd: str) -> None:
    result = run(runner, cmd, "--help")
    assert_ok(result)
    for opt in ("--format", "--out", "--speed-step", "--max-speed", "--band", "--road-class"):
        assert opt in result.stdout


def test_version(runner: CliRunner) -> None:
    result = run(runner, "--version")
    assert_ok(result)
    assert "aeroride" in result.stdout


ROOT = str(Path(__file__).parents[1])


def test_import_is_light() -> None:
    code = ("import sys, aeroride_cli.cli; "
            "print(','.join(m for m in ('matplotlib', 'pandas', 'scipy') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env={**os.environ, "PYTHONPATH": ROOT})
    assert out.stdout.strip() == ""

def test_default_pmi_run_needs_neither_pandas_nor_matplotlib() -> None:
    """The main job's summary output (`aeroride pmi` under 1.5 s wall) does not
    pay for the table and plot libraries (~0.35 s and more of imports)."""
    code = ("import sys; from typer.testing import CliRunner; from aeroride_cli.cli import app; "
            "r = CliRunner().invoke(app, ['pmi', '--track', 'circuit1', '--jobs', '1']); "
            "print(r.exit_code, ','.join(m for m in ('matplotlib', 'pandas') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env={**os.environ, "PYTHONPATH": ROOT})
    assert out.stdout.split() == ["0"]



def test_module_entry_point_help() -> None:
    out = subprocess.run([sys.executable, "-m", "aeroride_cli", "--help"], capture_output=True,
                         text=True, env={**os.environ, "PYTHONPATH": ROOT})
    assert out.returncode == 0, out.stderr
    assert "pmi" in out.stdout


# ---------------------------------------------------------------------------------------
# trim


@pytest.mark.parametrize("car", [None, "f3-baseline", "user"])
def test_trim_csv_columns(runner: CliRunner, setup_file: Path, car: str | None) -> None:
    args = ["trim", *FAST, "--format", "csv"]
    if car == "user":
        args.insert(1, str(setup_file))
    elif car is not None:
        args.insert(1, car)
    result = run(runner, *args)
    assert_ok(result)
    cols = header(result.stdout)
    assert cols[:len(TRIM_COLUMNS)] == TRIM_COLUMNS
    rows = read_csv(result.stdout)
    assert [float(r["speed_kmh"]) for r in rows][:3] == [0.0, 10.0, 20.0]
    static = load_setup(setup_file if car == "user" else resolve_setup(car))
    assert float(rows[0]["ride_height_front_mm"]) == pytest.approx(static.ride_height_front * 1e3)
    assert float(rows[0]["ride_height_rear_mm"]) == pytest.approx(static.ride_height_rear * 1e3)
    assert float(rows[-1]["downforce_n"]) > 0


def test_trim_json(runner: CliRunner, setup_file: Path) -> None:
    result = run(runner, "trim", setup_file, *FAST, "--format", "json")
    assert_ok(result)
    doc = strict_json(result.stdout)
    assert doc["car"] == "user car"
    assert doc["settings"]["speed_step_kmh"] == 10.0
    assert doc["settings"]["max_speed_kmh"] == 235.0
    assert doc["settings"]["band_hz"] == [0.1, 60.0]
    assert list(doc["rows"][0])[:len(TRIM_COLUMNS)] == TRIM_COLUMNS
    assert isinstance(doc["rows"][0]["floor_contact"], bool)


def test_trim_table(runner: CliRunner) -> None:
    result = run(runner, "trim", *FAST)
    assert_ok(result)
    assert "ride_height_front_mm" in result.stdout.splitlines()[0]


def test_trim_max_speed(runner: CliRunner) -> None:
    result = run(runner, "trim", "--speed-step", "10", "--max-speed", "100", "-f", "csv")
    assert_ok(result)
    assert float(read_csv(result.stdout)[-1]["speed_kmh"]) == 100.0


def test_csv_is_deterministic(runner: CliRunner, setup_file: Path) -> None:
    a = run(runner, "trim", setup_file, *FAST, "-f", "csv").stdout
    b = run(runner, "trim", setup_file, *FAST, "-f", "csv").stdout
    assert a == b
    assert "-0," not in a and "nan" not in a.lower()


# ---------------------------------------------------------------------------------------
# modes


def test_modes_csv(runner: CliRunner) -> None:
    result = run(runner, "modes", *FAST, "-f", "csv")
    assert_ok(result)
    assert header(result.stdout)[:len(MODES_COLUMNS)] == MODES_COLUMNS
    rows = read_csv(result.stdout)
    assert {r["mode"] for r in rows} == MODE_NAMES
    assert len(rows) == 4 * len({r["speed_kmh"] for r in rows})
    assert all(float(r["frequency_hz"]) > 0 for r in rows)


def test_modes_json(runner: CliRunner, setup_file: Path) -> None:
    result = run(runner, "modes", setup_file, *FAST, "-f", "json")
    assert_ok(result)
    doc = strict_json(result.stdout)
    assert doc["car"] == "user car"
    assert list(doc["rows"][0])[:len(MODES_COLUMNS)] == MODES_COLUMNS
    assert isinstance(doc["rows"][0]["unstable"], bool)


# ---------------------------------------------------------------------------------------
# response


def test_response_one_speed(runner: CliRunner) -> None:
    result = run(runner, "response", "--speed", "150", "-f", "csv", "--band", "0.5", "30")
    assert_ok(result)
    cols = header(result.stdout)
    assert cols[0] == "frequency_hz"
    assert "speed_kmh" not in cols
    for c in ("pitch_moment_nm_per_m", "aerobalance_per_m", "ride_height_front_mm_per_m",
              "ride_height_rear_mm_per_m", "tyre_load_front_n_per_m"):
        assert c in cols
    rows = read_csv(result.stdout)
    f = [float(r["frequency_hz"]) for r in rows]
    assert f[0] == pytest.approx(0.5) and f[-1] == pytest.approx(30.0)
    # the body follows a long road wave: ~1000 mm of body per m of road at low frequency
    assert float(rows[0]["body_front_mm_per_m"]) == pytest.approx(1000.0, rel=0.05)


def test_response_several_speeds_long_form(runner: CliRunner, setup_file: Path) -> None:
    result = run(runner, "response", setup_file, "--speed", "100", "--speed", "200", *FAST,
                 "-f", "csv")
    assert_ok(result)
    assert header(result.stdout)[:2] == ["speed_kmh", "frequency_hz"]
    rows = read_csv(result.stdout)
    assert {r["speed_kmh"] for r in rows} == {"100", "200"}


def test_response_json(runner: CliRunner) -> None:
    result = run(runner, "response", "--speed", "120", *FAST, "-f", "json")
    assert_ok(result)
    doc = strict_json(result.stdout)
    assert doc["speeds_kmh"] == [120.0]
    assert "pitch_moment_nm_per_m" in doc["rows"][0]


# ---------------------------------------------------------------------------------------
# pmi


def test_pmi_json_keys(runner: CliRunner) -> None:
    result = run(runner, "pmi", *FAST, "-f", "json")
    assert_ok(result)
    doc = strict_json(result.stdout)
    assert PMI_KEYS <= set(doc)
    assert "pmi_normalised" not in doc and "abi_normalised" not in doc
    assert doc["track"] == "circuit 1"
    assert doc["speed_range_kmh"] == [56.0, 216.0]
    assert doc["road_class"] == "C"
    assert doc["pmi"] > 0 and doc["abi"] > 0 and doc["pmi_half_step"] > 0
    vd = doc["variance_density"]
    assert set(vd[0]) == {"speed_kmh", "pitch_moment_var", "aerobalance_var",
                          "tyre_load_front_var", "tyre_load_rear_var",
                          "ride_height_front_var", "ride_height_rear_var"}
    assert vd[0]["speed_kmh"] == 56.0 and vd[-1]["speed_kmh"] == 216.0
    assert isinstance(doc["grid_dependent"], bool)
    assert isinstance(doc["warnings"], list)


def test_pmi_baseline_and_options(runner: CliRunner, setup_file: Path, tmp_path: Path) -> None:
    track = tmp_path / "track.yaml"
    track.write_text(TRACK_YAML)
    result = run(runner, "pmi", setup_file, "--track", track, "--baseline", setup_file, *FAST,
                 "--road-class", "d", "-f", "json")
    assert_ok(result)
    doc = strict_json(result.stdout)
    assert doc["track"] == "test track"
    assert doc["road_class"] == "D"
    assert doc["speed_range_kmh"] == [60.0, 200.0]
    assert doc["pmi_normalised"] == pytest.approx(1.0)
    assert doc["abi_normalised"] == pytest.approx(1.0)


def test_pmi_road_class_scales(runner: CliRunner) -> None:
    c = strict_json(run(runner, "pmi", *FAST, "-f", "json").stdout)
    d = strict_json(run(runner, "pmi", *FAST, "-f", "json", "--road-class", "D").stdout)
    assert d["pmi"] / c["pmi"] == pytest.approx(4.0)


def test_pmi_table_and_csv(runner: CliRunner) -> None:
    table = run(runner, "pmi", *FAST, "--track", "circuit2")
    assert_ok(table)
    assert "PMI" in table.stdout and "circuit 2" in table.stdout
    result = run(runner, "pmi", *FAST, "--track", "circuit2", "-f", "csv")
    assert_ok(result)
    rows = read_csv(result.stdout)
    assert len(rows) == 1
    assert rows[0]["track"] == "circuit 2" and float(rows[0]["pmi"]) > 0


def test_pmi_jobs_equal(runner: CliRunner) -> None:
    one = strict_json(run(runner, "pmi", *FAST, "--jobs", "1", "-f", "json").stdout)
    two = strict_json(run(runner, "pmi", *FAST, "--jobs", "2", "-f", "json").stdout)
    assert one == two


def test_pmi_dask_backend(runner: CliRunner) -> None:
    pytest.importorskip("dask.distributed")
    one = strict_json(run(runner, "pmi", *FAST, "-f", "json").stdout)
    result = run(runner, "pmi", *FAST, "--backend", "dask", "-f", "json")
    assert_ok(result)
    assert strict_json(result.stdout) == one


def test_pmi_floor_contact_everywhere_is_computation_error(runner: CliRunner,
                                                          tmp_path: Path) -> None:
    low = tmp_path / "low.yaml"
    low.write_text(SETUP_YAML.replace("front: 20", "front: 0.5").replace("rear: 36", "rear: 0.8"))
    result = run(runner, "pmi", low, *FAST)
    assert_bad(result, 1, "no PMI", "floor contact")


def test_pmi_fail_above_gate(runner: CliRunner) -> None:
    result = run(runner, "pmi", *FAST, "--baseline", "f3-baseline", "--fail-above", "0.5",
                 "-f", "json")
    assert_bad(result, 3, "--fail-above")
    assert strict_json(result.stdout)["pmi_normalised"] == pytest.approx(1.0)
    assert run(runner, "pmi", *FAST, "--baseline", "f3-baseline",
               "--fail-above", "1.5").exit_code == 0


# ---------------------------------------------------------------------------------------
# --out


@pytest.mark.parametrize(("args", "files"), [
    (["trim"], ["trim.csv", "trim_ride_heights.png", "trim_aero.png"]),
    (["modes"], ["modes.csv", "modes_frequency_damping.png", "modes_eigenvalues.png"]),
    (["response", "--speed", "150"], ["response.csv", "response_gain.png"]),
    (["pmi", "--baseline", "f3-baseline"],
     ["pmi.json", "pmi_variance_density.csv", "pmi_variance_density.png",
      "pmi_road_holding.png"]),
])
def test_out_writes_tables_and_plots(runner: CliRunner, tmp_path: Path, args: list[str],
                                     files: list[str]) -> None:
    out = tmp_path / "new" / "dir"
    result = run(runner, *args, *FAST, "-f", "json", "--out", out)
    assert_ok(result)
    strict_json(result.stdout)  # stdout still carries the result
    assert sorted(p.name for p in out.iterdir()) == sorted(files)
    for name in files:
        data = (out / name).read_bytes()
        if name.endswith(".png"):
            assert data[:8] == b"\x89PNG\r\n\x1a\n"
            assert len(data) > 10_000
        elif name.endswith(".json"):
            assert PMI_KEYS <= set(strict_json(data.decode()))
        else:
            assert len(read_csv(data.decode())) > 1


def test_out_pmi_density_csv_covers_grid(runner: CliRunner, tmp_path: Path) -> None:
    result = run(runner, "pmi", *FAST, "--out", tmp_path)
    assert_ok(result)
    rows = read_csv((tmp_path / "pmi_variance_density.csv").read_text())
    speeds = [float(r["speed_kmh"]) for r in rows]
    assert speeds[0] == 0.0 and max(speeds) >= 216.0
    assert header((tmp_path / "pmi_variance_density.csv").read_text())[:3] == [
        "speed_kmh", "pitch_moment_var", "aerobalance_var"]
    assert any(r["in_index"] == "True" for r in rows)


def test_out_refuses_to_overwrite_input(runner: CliRunner, tmp_path: Path) -> None:
    setup = tmp_path / "trim.csv"          # a setup file that has the name of an output
    setup.write_text(SETUP_YAML)
    result = run(runner, "trim", setup, *FAST, "--out", tmp_path)
    assert_bad(result, 1, "input file")
    assert setup.read_text() == SETUP_YAML


def test_out_is_a_file(runner: CliRunner, tmp_path: Path) -> None:
    target = tmp_path / "file"
    target.write_text("x")
    assert_bad(run(runner, "trim", *FAST, "--out", target), 1, "not a directory")


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0,
                    reason="needs a non-root POSIX user for a read-only directory")
def test_out_read_only_dir(runner: CliRunner, tmp_path: Path) -> None:
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        assert_bad(run(runner, "trim", *FAST, "--out", ro), 1, "permission denied")
    finally:
        ro.chmod(0o755)


# ---------------------------------------------------------------------------------------
# bad input


@pytest.mark.parametrize(("args", "option"), [
    (["trim", "--band", "60", "0.1"], "--band"),
    (["trim", "--band", "0", "60"], "--band"),
    (["trim", "--speed-step", "0"], "--speed-step"),
    (["modes", "--speed-step", "-2.5"], "--speed-step"),
    (["trim", "--speed-step", "abc"], "--speed-step"),
    (["trim", "--speed-step", "0.0001"], "--speed-step"),
    (["trim", "--max-speed", "-1"], "--max-speed"),
    (["trim", "--max-speed", "nan"], "--max-speed"),
    (["modes", "--road-class", "Z"], "--road-class"),
    (["pmi", "--road-class", "CC"], "--road-class"),
    (["trim", "--format", "xml"], "--format"),
    (["response"], "--speed"),
    (["response", "--speed", "0"], "--speed"),
    (["response", "--speed", "-50"], "--speed"),
    (["pmi", "--track", "nowhere"], "--track"),
    (["pmi", "--baseline", "nocar"], "--baseline"),
    (["pmi", "--jobs", "-5"], "--jobs"),
    (["pmi", "--scheduler", "localhost"], "--scheduler"),
    (["pmi", "--backend", "loky", "--scheduler", "tcp://localhost:8786"], "--scheduler"),
    (["pmi", "--backend", "spark"], "--backend"),
])
def test_bad_options_exit_2(runner: CliRunner, args: list[str], option: str) -> None:
    assert_bad(run(runner, *args), 2, option)


def test_missing_setup_file(runner: CliRunner, tmp_path: Path) -> None:
    assert_bad(run(runner, "trim", tmp_path / "missing.yaml"), 2, "missing.yaml", "not found")


def test_unknown_bundled_setup(runner: CliRunner) -> None:
    assert_bad(run(runner, "modes", "no-such-car"), 2, "no-such-car")


def test_invalid_setup_names_key(runner: CliRunner, tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(SETUP_YAML.replace("gap: 6", "gap: -6"))
    assert_bad(run(runner, "trim", bad, *FAST), 2, "bad.yaml", "rear.bump_stop.gap")


def test_broken_yaml(runner: CliRunner, tmp_path: Path) -> None:
    bad = tmp_path / "broken.yaml"
    bad.write_text("name: [\n")
    assert_bad(run(runner, "pmi", bad, *FAST), 2, "broken.yaml")


def test_internal_error_is_short(runner: CliRunner, monkeypatch: pytest.MonkeyPatch) -> None:
    import aeroride_cli.analysis as analysis

    def boom(*args: object, **kwargs: object) -> None:
        raise RuntimeError("kaboom")

    monkeypatch.setattr(analysis, "trim_sweep", boom)
    monkeypatch.delenv("AERORIDE_DEBUG", raising=False)
    result = run(runner, "trim", *FAST)
    assert_bad(result, 1, "internal error", "kaboom")
    debug = run(runner, "trim", *FAST, env={"AERORIDE_DEBUG": "1"})
    assert debug.exit_code == 1
    assert "Traceback" in debug.stderr
