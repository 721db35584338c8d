"""The sweep point store: a damaged or mismatched saved point is recomputed, never trusted.

Every test saves the real points of a small sweep, damages one file the way a full
disk, a killed copy or a hand edit would, and checks that the next run recomputes
exactly the damaged point (the others are reused) and gives the same table as a run
without a store.
"""

from __future__ import annotations

import io
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from aeroride_cli import sweep
from aeroride_cli.io import load_setup, load_track, resolve_setup, setup_to_dict
from aeroride_cli.model.car import Settings

SETTINGS = Settings(speed_step=10 / 3.6)


@pytest.fixture(scope="module")
def case() -> sweep.Case:
    path = resolve_setup(None)
    return sweep.sweep_case(setup_to_dict(load_setup(path)), str(path),
                            [("front_gap", [2.0])])


@pytest.fixture(scope="module")
def tracks() -> list[Any]:
    return [load_track("circuit1")]


@pytest.fixture(scope="module")
def reference(case: sweep.Case, tracks: list[Any]) -> sweep.SweepRun:
    return sweep.run_cases([case], SETTINGS, tracks, n_jobs=1)


def _pmis(run: sweep.SweepRun) -> list[float]:
    return [float(idx.pmi) for cr in run.cases for _, idx in cr.rows]


def _saved(case: sweep.Case, tracks: list[Any], tmp_path: Path
           ) -> tuple[sweep.PointStore, list[Path]]:
    store = sweep.PointStore(tmp_path / "pts")
    first = sweep.run_cases([case], SETTINGS, tracks, n_jobs=1, store=store)
    assert first.stats == sweep.PointStats(total=2, computed=2, reused=0)
    return store, sorted(store.directory.glob("*.npz"))


def _rerun(store: sweep.PointStore, case: sweep.Case, tracks: list[Any],
           reference: sweep.SweepRun, computed: int) -> None:
    again = sweep.run_cases([case], SETTINGS, tracks, n_jobs=1, store=store)
    assert again.stats == sweep.PointStats(total=2, computed=computed, reused=2 - computed)
    assert _pmis(again) == _pmis(reference)


def test_empty_saved_point_is_recomputed(case: sweep.Case, tracks: list[Any],
                                         reference: sweep.SweepRun, tmp_path: Path) -> None:
    """A zero-byte point (a full disk, a kill while the file system flushed) -> recomputed
    (np.load raises EOFError on it)."""
    store, files = _saved(case, tracks, tmp_path)
    files[0].write_bytes(b"")
    _rerun(store, case, tracks, reference, computed=1)
    assert files[0].stat().st_size > 0           # saved again, whole


@pytest.mark.parametrize("keep", [0.5, 0.9, 0.99])
def test_truncated_saved_point_is_recomputed(case: sweep.Case, tracks: list[Any],
                                             reference: sweep.SweepRun, tmp_path: Path,
                                             keep: float) -> None:
    store, files = _saved(case, tracks, tmp_path)
    data = files[1].read_bytes()
    files[1].write_bytes(data[:int(len(data) * keep)])
    _rerun(store, case, tracks, reference, computed=1)


def test_point_saved_under_another_key_is_not_trusted(case: sweep.Case, tracks: list[Any],
                                                      reference: sweep.SweepRun,
                                                      tmp_path: Path) -> None:
    """Both points copied over each other's names: both are recomputed, and the table
    equals the run without a store (trusting them would swap the two cars' PMIs)."""
    store, (a, b) = _saved(case, tracks, tmp_path)
    tmp = a.with_suffix(".swap")
    shutil.move(a, tmp)
    shutil.move(b, a)
    shutil.move(tmp, b)
    _rerun(store, case, tracks, reference, computed=2)


def _rewrite(path: Path, change: Any) -> None:
    with np.load(path, allow_pickle=False) as npz:
        arrays = {k: npz[k] for k in npz.files}
    change(arrays)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    path.write_bytes(buf.getvalue())


@pytest.mark.parametrize("what", ["speeds", "shape", "trim_shape", "no_key", "car", "field"])
def test_saved_point_with_wrong_content_is_recomputed(case: sweep.Case, tracks: list[Any],
                                                      reference: sweep.SweepRun,
                                                      tmp_path: Path, what: str) -> None:
    """Its key is right but the content does not fit it: other speeds, an array with
    one value too few, a point without its stored key, a car name that is not text,
    a missing field."""
    store, files = _saved(case, tracks, tmp_path)

    def change(arrays: dict[str, np.ndarray]) -> None:
        if what == "speeds":
            arrays["speed"] = arrays["speed"] * 1.001
        elif what == "shape":
            arrays["pitch_moment"] = arrays["pitch_moment"][:-1]
        elif what == "trim_shape":
            arrays["trim.ride_height_front"] = arrays["trim.ride_height_front"][1:]
        elif what == "no_key":
            del arrays["__key__"]
        elif what == "car":
            arrays["car"] = np.asarray(3.0)
        else:
            del arrays["aerobalance"]

    _rewrite(files[0], change)
    _rerun(store, case, tracks, reference, computed=1)


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0,
                    reason="file modes do not stop root")
def test_unreadable_saved_point_is_recomputed(case: sweep.Case, tracks: list[Any],
                                              reference: sweep.SweepRun,
                                              tmp_path: Path) -> None:
    store, files = _saved(case, tracks, tmp_path)
    files[0].chmod(0)
    _rerun(store, case, tracks, reference, computed=1)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no named pipes")
def test_fifo_in_place_of_a_point_is_not_opened(case: sweep.Case, tracks: list[Any],
                                                reference: sweep.SweepRun,
                                                tmp_path: Path) -> None:
    """A named pipe under a point's name would block a reader forever: it is skipped
    and replaced by the recomputed point."""
    store, files = _saved(case, tracks, tmp_path)
    files[0].unlink()
    os.mkfifo(files[0])
    _rerun(store, case, tracks, reference, computed=1)
    assert files[0].is_file()
