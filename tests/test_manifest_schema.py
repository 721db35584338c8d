"""Batch manifests are validated by pydantic models like the setup files: a bad manifest
exits with status 2 and one paragraph naming the manifest, the key path, what was
expected and what arrived, never a traceback (typer's CliRunner)."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from aeroride_cli import sweep
from aeroride_cli.cli import app
from aeroride_cli.errors import InputError
from aeroride_cli.io.schema import (
    DEFAULT_TRACKS,
    ManifestModel,
    ManifestSettingsModel,
    ManifestSweepModel,
)

CAR = "cars: [f3-baseline]\n"


def _batch(tmp_path: Path, text: str) -> tuple[Path, str, int]:
    """Run ``aeroride batch`` on a manifest with ``text``: (path, error line, status)."""
    m = tmp_path / "manifest.yaml"
    m.write_text(text)
    r = CliRunner().invoke(app, ["batch", str(m), "-q", "-j", "1", "--speed-step", "20"])
    assert "Traceback" not in r.output and "internal error" not in r.output, r.output
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("aeroride: error:")]
    assert len(lines) == 1, r.stderr
    return m, lines[0], r.exit_code


@pytest.mark.parametrize("text, key, expected, got", [
    # unknown keys, with the valid keys of that mapping and the nearest one
    (CAR + "sweepz: []\n", "sweepz", "did you mean 'sweeps'? valid keys: version, cars",
     None),
    (CAR + "sweeps:\n  - {param: rear_gap, valuez: [4]}\n", "sweeps[0].valuez",
     "valid keys: name, param, values, grid, preset", None),
    (CAR + "settings: {speedstep: 5}\n", "settings.speedstep",
     "did you mean 'speed_step'?", None),
    ("cars:\n  - {setup: f3-baseline, lable: x}\n", "cars[0].lable",
     "valid keys: setup, label", None),
    # wrong types
    (CAR + "settings: {max_speed: '200'}\n", "settings.max_speed",
     "expected a positive number of km/h", "'200' (a string)"),
    (CAR + "fail_above: high\n", "fail_above", "expected a number", "'high' (a string)"),
    (CAR + "settings: [5]\n", "settings", "expected a mapping of keys", "a list [5]"),
    (CAR + "sweeps: {param: rear_gap}\n", "sweeps", "expected a list of sweeps",
     "a mapping {'param': 'rear_gap'}"),
    (CAR + "sweeps:\n  - param: 5\n", "sweeps[0].param", "expected a parameter name",
     "5"),
    (CAR + "sweeps:\n  - grid: [rear_gap]\n", "sweeps[0].grid",
     "expected a mapping of parameter -> values", "a list ['rear_gap']"),
    (CAR + "gates: [5]\n", "gates[0]", "expected a condition such as", "5"),
    ("cars: [7]\n", "cars[0]", "expected a bundled name or a file path", "7"),
    (CAR + "version: true\n", "version", "expected 1", "true (a boolean)"),
    # NaN and infinity
    (CAR + "settings: {speed_step: .nan}\n", "settings.speed_step",
     "expected a positive number of km/h", "nan"),
    (CAR + "fail_above: .inf\n", "fail_above", "expected a finite number", "inf"),
    (CAR + "sweeps:\n  - param: rear_gap\n    values: [4, .nan]\n", "sweeps[0].values",
     "a non-empty list of finite numbers", "a list [4, nan]"),
    (CAR + "sweeps:\n  - grid: {rear_gap: .inf}\n", "sweeps[0].grid.rear_gap",
     "a non-empty list of finite numbers", "inf"),
    (CAR + "settings: {band: [.nan, 60]}\n", "settings.band",
     "expected [f1, f2] with 0.001 <= f1 < f2 <= 1000 in Hz", "a list [nan, 60]"),
    # zero or negative where a positive number is needed; a band out of its limits
    (CAR + "settings: {speed_step: 0}\n", "settings.speed_step",
     "expected a positive number of km/h", "0"),
    (CAR + "settings: {max_speed: -235}\n", "settings.max_speed",
     "expected a positive number of km/h", "-235"),
    (CAR + "settings: {band: [0.1, 1.0e31]}\n", "settings.band",
     "0.001 <= f1 < f2 <= 1000", "a list [0.1, 1e+31]"),
    (CAR + "settings: {band: [60, 0.1]}\n", "settings.band", "f1 < f2", "a list [60, 0.1]"),
    # missing required keys, empty lists
    ("tracks: [circuit1]\n", "cars", "required key is missing", None),
    ("cars:\n  - {label: x}\n", "cars[0].setup", "required key is missing", None),
    ("cars: []\n", "cars", "expected a non-empty list of setups", "a list []"),
    (CAR + "tracks: []\n", "tracks", "expected a non-empty list of tracks", "a list []"),
    (CAR + "sweeps:\n  - param: rear_gap\n    values: []\n", "sweeps[0].values",
     "a non-empty list", "a list []"),
    (CAR + "sweeps:\n  - grid: {}\n", "sweeps[0].grid", "a mapping of parameter -> values",
     "a mapping {}"),
    # one kind per sweep
    (CAR + "sweeps:\n  - param: rear_gap\n    values: [4]\n    grid: {front_gap: [1]}\n",
     "sweeps[0]", "give exactly one of param (with optional values), grid or preset",
     "param and grid"),
    (CAR + "sweeps:\n  - {param: rear_gap}\n  - {values: [4], grid: {front_gap: [1]}}\n",
     "sweeps[1]", "values go with param only", "values with grid"),
    (CAR + "sweeps:\n  - {name: only-a-name}\n", "sweeps[0]", "give exactly one of",
     "none of them"),
    (CAR + "sweeps:\n  - {preset: paper}\n  - {preset: paper}\n", "sweeps[1].name",
     "two sweeps are named 'paper'", None),
    (CAR + "sweeps:\n  - preset: papers\n", "sweeps[0].preset", "unknown preset 'papers'",
     None),
])
def test_bad_manifest_names_file_key_expected_and_got(
        tmp_path: Path, text: str, key: str, expected: str, got: str | None) -> None:
    m, line, code = _batch(tmp_path, text)
    assert code == 2, line
    assert line.startswith(f"aeroride: error: {m}: {key}: "), line
    assert expected in line
    if got is not None:
        assert line.endswith(f"got {got}"), line


def test_every_problem_of_a_manifest_is_listed_at_once(tmp_path: Path) -> None:
    """Like a setup file: one paragraph with each bad key, first the first one."""
    m, line, code = _batch(tmp_path, "cars: [f3-baseline]\nsettings: {speed_step: -1, "
                                     "road_class: Z}\nfail_above: x\nbogus: 1\n")
    assert code == 2
    assert line.startswith(f"aeroride: error: {m}: 4 problems: settings.speed_step: ")
    for part in ("settings.road_class: expected an ISO 8608 road class A..H, got 'Z'",
                 "fail_above: expected a number, got 'x'", "bogus: unknown key"):
        assert part in line


def test_files_named_by_a_manifest_are_relative_to_it(tmp_path: Path) -> None:
    """A car path is found next to the manifest, not in the working directory; a missing
    one names the manifest, the key and the full path looked for."""
    (tmp_path / "sub").mkdir()
    m, line, code = _batch(tmp_path, "cars: [sub/car.yaml, {setup: sub/other.yaml}]\n")
    assert code == 2
    assert line == (f"aeroride: error: {m}: cars[0]: file "
                    f"'{tmp_path / 'sub' / 'car.yaml'}' not found")
    (tmp_path / "sub" / "car.yaml").write_text(
        (Path(__file__).parents[1] / "setups" / "f3-baseline.yaml").read_text())
    m, line, code = _batch(tmp_path, "cars: [sub/car.yaml, {setup: sub/other.yaml}]\n")
    assert code == 2
    assert line == (f"aeroride: error: {m}: cars[1].setup: file "
                    f"'{tmp_path / 'sub' / 'other.yaml'}' not found")


def test_load_manifest_gives_the_validated_dataclass(tmp_path: Path) -> None:
    """Defaults, conversions (a number -> one value, a range text -> its values, ints ->
    floats, the road class upper-cased, settings only as given and in the file's order)
    and key paths kept for the later messages."""
    m = tmp_path / "m.yaml"
    m.write_text("version: 1\ncars:\n  - f3-baseline\n  - {setup: f3-baseline, label: b}\n"
                 "settings: {road_class: ' d ', speed_step: 5}\nsweeps:\n"
                 "  - {param: ' rear_gap ', values: 5}\n  - {grid: {front_gap: '0:2:1', "
                 "rear_gap: null}}\n  - {preset: paper, name: p}\nfail_above: 2\n"
                 "gates: ['pmi_normalised<=1.1']\nbaseline: null\n")
    got = sweep.load_manifest(m)
    setups = Path(__file__).parents[1] / "setups"
    assert got.cars == (("f3-baseline", setups / "f3-baseline.yaml"),
                        ("b", setups / "f3-baseline.yaml"))
    assert got.baseline is None
    assert [t.stem for t in got.tracks] == list(DEFAULT_TRACKS)
    assert got.settings == {"road_class": "D", "speed_step": 5.0}
    assert list(got.settings) == ["road_class", "speed_step"]
    assert got.fail_above == 2.0 and isinstance(got.fail_above, float)
    assert [g.text for g in got.gates] == ["pmi_normalised<=1.1"]
    assert got.sweeps == (
        sweep.ManifestSweep("rear_gap", (("rear_gap", (5.0,)),), None, "sweeps[0]"),
        sweep.ManifestSweep("front_gap;rear_gap", (("front_gap", (0.0, 1.0, 2.0)),
                                                   ("rear_gap", None)), None, "sweeps[1]",
                            single=False),
        sweep.ManifestSweep("p", (), "paper", "sweeps[2]"))


def test_manifest_key_lists_are_the_models_fields() -> None:
    """The key lists the docs test reads are those the models accept."""
    assert sweep.MANIFEST_KEYS == tuple(ManifestModel.model_fields)
    assert sweep.MANIFEST_SETTINGS == tuple(ManifestSettingsModel.model_fields)
    assert sweep.MANIFEST_SWEEP_KEYS == tuple(ManifestSweepModel.model_fields)
    assert sweep.DEFAULT_TRACKS == DEFAULT_TRACKS


def test_an_empty_sweeps_list_is_the_cars_alone(tmp_path: Path) -> None:
    """``sweeps: []`` (and null) is the documented default, not an error."""
    for text in ("sweeps: []\n", "sweeps: null\n", ""):
        m = tmp_path / "m.yaml"
        m.write_text(CAR + text)
        assert sweep.load_manifest(m).sweeps == ()


def test_a_huge_integer_is_refused_not_a_crash(tmp_path: Path) -> None:
    """An integer too large for a float is refused as not finite."""
    m = tmp_path / "m.yaml"
    m.write_text(CAR + f"fail_above: {10 ** 400}\n")
    with pytest.raises(InputError, match=r"fail_above: expected a finite number"):
        sweep.load_manifest(m)
