"""The output edge: atomic file writing, JSON/CSV serialisation, plots."""

from __future__ import annotations

import errno
import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

from aeroride_cli.errors import OutputError
from aeroride_cli.model.car import Settings
from aeroride_cli.report import files, tables
from tests.cars import f3_like


def test_write_atomic_writes_and_replaces(tmp_path: Path) -> None:
    target = tmp_path / "a.csv"
    files.write_atomic(target, "one\n")
    files.write_atomic(target, b"two\n")
    assert target.read_bytes() == b"two\n"
    assert [p.name for p in tmp_path.iterdir()] == ["a.csv"]   # no temp file left


def test_write_atomic_refuses_input(tmp_path: Path) -> None:
    setup = tmp_path / "car.yaml"
    setup.write_text("name: x\n")
    link = tmp_path / "link.yaml"
    link.symlink_to(setup)
    with pytest.raises(OutputError, match="input file"):
        files.write_atomic(setup, "oops", inputs=[setup])
    with pytest.raises(OutputError, match="input file"):
        files.write_atomic(link, "oops", inputs=[setup])
    assert setup.read_text() == "name: x\n"


def test_write_atomic_full_disk(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def full(*args: object, **kwargs: object) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "replace", full)
    with pytest.raises(OutputError, match="no space left"):
        files.write_atomic(tmp_path / "x.png", b"data")
    assert list(tmp_path.iterdir()) == []      # the temporary file is removed


def test_write_atomic_missing_dir(tmp_path: Path) -> None:
    with pytest.raises(OutputError, match="cannot write"):
        files.write_atomic(tmp_path / "nope" / "x.csv", "x")


def test_prepare_out_dir(tmp_path: Path) -> None:
    setup = tmp_path / "out" / "pmi.json"
    out = files.prepare_out_dir(tmp_path / "out", inputs=[tmp_path / "car.yaml"],
                                names=["pmi.json"])
    assert out.path.is_dir()
    out.write("pmi.json", "{}\n")
    assert setup.read_text() == "{}\n" and out.written == [setup.resolve()]
    with pytest.raises(OutputError, match="input file"):
        files.prepare_out_dir(tmp_path / "out", inputs=[setup], names=["pmi.json"])
    with pytest.raises(OutputError, match="not a directory"):
        files.prepare_out_dir(setup)


def test_json_has_no_nan() -> None:
    text = tables.to_json({"a": float("nan"), "b": [np.inf, np.float64(1.5), -0.0],
                           "c": np.array([1, 2]), "d": (np.bool_(True), None)})
    assert json.loads(text) == {"a": None, "b": [None, 1.5, 0.0], "c": [1, 2],
                                "d": [True, None]}
    assert "-0.0" not in text


def test_settings_dict_units() -> None:
    s = Settings(speed_step=2.5 / 3.6, max_speed=235 / 3.6, band=(0.1, 60.0), road_class="D")
    assert tables.settings_dict(s) == {"speed_step_kmh": 2.5, "max_speed_kmh": 235.0,
                                       "band_hz": [0.1, 60.0], "road_class": "D"}


def test_speed_ranges_text() -> None:
    v = np.arange(0, 11) * 10 / 3.6
    mask = np.zeros(11, dtype=bool)
    mask[[2, 3, 4, 8]] = True
    assert tables.speed_ranges_text(v, mask) == "20-40, 80 km/h"
    assert tables.speed_ranges_text(v, np.zeros(11, dtype=bool)) == ""


def test_tables_and_plots_of_a_model_car(tmp_path: Path) -> None:
    from aeroride_cli import analysis
    from aeroride_cli.report import plots

    car = f3_like()
    settings = Settings(speed_step=20 / 3.6)
    trim = analysis.trim_sweep(car, settings)
    df = tables.trim_table(trim)
    assert list(df.columns[:13]) == list(tables.TRIM_COLUMNS)
    assert df["ride_height_front_mm"].iloc[0] == pytest.approx(20.0)
    csv = tables.to_csv(df)
    assert csv.splitlines()[1].startswith("0,20,36,")
    png = plots.figure_png(plots.trim_aero_figure(trim, car.name))
    assert png[:4] == b"\x89PNG"
    ax = plots.ride_height_plot(trim)          # one panel on a new figure
    assert ax.get_xlabel() == "speed [km/h]"
    m = analysis.modes(car, settings)
    mt = tables.modes_table(m)
    assert len(mt) == 4 * trim.speed.size
    assert plots.eigenvalue_plot(m).get_xlabel().startswith("Re")
    assert all(math.isfinite(x) for x in mt["frequency_hz"])


def test_atomic_write_bytes_replaces_whole_or_not_at_all(tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    """The one atomic writer of the package: the new file is complete with the mode
    asked for (0644, or owner-only with mode=None as the sweep's point store writes);
    a failing rename leaves the old file and no temporary file."""
    import stat

    target = tmp_path / "x.bin"
    files.atomic_write_bytes(target, b"first")
    assert target.read_bytes() == b"first"
    assert stat.S_IMODE(target.stat().st_mode) == 0o644
    private = tmp_path / "p.npz"
    files.atomic_write_bytes(private, b"point", mode=None, sync_dir=True)
    assert stat.S_IMODE(private.stat().st_mode) == 0o600

    def full(*args: object, **kwargs: object) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "replace", full)
    with pytest.raises(OSError):
        files.atomic_write_bytes(target, b"second")
    assert target.read_bytes() == b"first"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.npz", "x.bin"]
