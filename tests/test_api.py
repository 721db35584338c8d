"""The Python API (docs/api.md): its example runs, and its results are the commands'."""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from aeroride_cli import api
from aeroride_cli.cli import app

DOC = Path(__file__).parents[1] / "docs" / "api.md"


def test_docs_example_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Every python block of docs/api.md runs as written (in a scratch directory)."""
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(encoding="utf-8"), re.S)
    assert blocks
    monkeypatch.chdir(tmp_path)
    for code in blocks:
        exec(compile(code, str(DOC), "exec"), {})  # noqa: S102
    assert (tmp_path / "pmi.png").stat().st_size > 1000


def test_pmi_equals_the_command() -> None:
    """api.pmi gives the PMI and ABI that ``aeroride pmi --format json`` prints (same
    settings), so the API and the command cannot drift apart."""
    r = CliRunner().invoke(app, ["pmi", "--track", "circuit1", "--speed-step", "10",
                                 "--jobs", "1", "--format", "json"],
                           env={**os.environ, "AERORIDE_DEBUG": ""})
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    res = api.pmi(api.load_car(), api.load_track("circuit1"), api.settings(speed_step=10 / 3.6))
    assert res.index.complete
    assert res.pmi == pytest.approx(doc["pmi"], rel=1e-9)
    assert res.index.abi == pytest.approx(doc["abi"], rel=1e-9)


def test_table_and_figure_of_each_result() -> None:
    """table() and figure() accept every result; a figure drawn into given axes is the
    axes' figure."""
    from matplotlib.figure import Figure

    car, s = api.load_car(), api.settings(speed_step=20 / 3.6)
    for result in (api.trim(car, s), api.modes(car, s), api.response(car, [40.0], s)):
        assert len(api.table(result)) > 0
        assert isinstance(api.figure(result), Figure)
        fig = Figure()
        ax = fig.add_subplot()
        assert api.figure(result, ax) is fig
    with pytest.raises(TypeError):
        api.table(object())


def test_bad_setup_raises_input_error(tmp_path: Path) -> None:
    from aeroride_cli.errors import InputError

    with pytest.raises(InputError, match="not found"):
        api.load_car(tmp_path / "missing.yaml")


def test_sweep_equals_the_command() -> None:
    """api.sweep gives the rows of ``aeroride sweep --format json`` (same grid, track
    and settings): PMI and normalised PMI per variant."""
    r = CliRunner().invoke(app, ["sweep", "-p", "front_gap", "--values", "8,10", "-t",
                                 "circuit1", "--speed-step", "10", "-j", "1", "-q",
                                 "--format", "json"])
    assert r.exit_code == 0, r.output
    want = {(row["param"], row["value"]): row for row in json.loads(r.stdout)["rows"]}
    run = api.sweep(params=[("front_gap", [8.0, 10.0])], tracks=["circuit1"],
                    settings=api.settings(speed_step=10 / 3.6))
    rows = run.cases[0].rows
    assert len(rows) == len(want) == 3
    for variant, index in rows:
        value = variant.spec.value
        row = want[(variant.spec.param, value)]
        for key in ("pmi", "pmi_normalised", "pmi_partial"):
            got, expected = getattr(index, key), row[key]
            assert (got is None) == (expected is None), key
            if expected is not None:
                assert got == pytest.approx(expected, rel=1e-12), key


def test_paper_equals_the_command() -> None:
    """api.paper evaluates the markers ``aeroride paper`` prints: the same values and
    the same pass count; table() gives one row per marker."""
    r = CliRunner().invoke(app, ["paper", "--format", "json"])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    result = api.paper()
    assert result.n_passed == doc["passed"]
    ours = {m["key"]: m["value"] for m in result.rows()}
    for row in doc["rows"]:
        # a marker without a value (no zero crossing, say) is NaN here and null in JSON
        expected = float("nan") if row["value"] is None else row["value"]
        assert ours[row["key"]] == pytest.approx(expected, rel=1e-12, nan_ok=True)
    assert len(api.table(result)) == doc["total"]


def test_batch_equals_the_command(tmp_path: Path) -> None:
    """api.batch runs a manifest like ``aeroride batch --format json``, with the
    manifest's settings: the same PMI per case and row."""
    manifest = tmp_path / "batch.yaml"
    manifest.write_text("settings: {speed_step: 10}\ncars: [f3-baseline]\n"
                        "tracks: [circuit1]\nsweeps:\n  - param: rear_gap\n"
                        "    values: [4, 6]\n", encoding="utf-8")
    r = CliRunner().invoke(app, ["batch", str(manifest), "-j", "1", "-q",
                                 "--format", "json"])
    assert r.exit_code == 0, r.output
    want = sorted((row["case"], row["param"], str(row["value"]), row["pmi"])
                  for row in json.loads(r.stdout)["rows"])
    run = api.batch(manifest)
    got = sorted((cr.case.name, v.spec.param, str(v.spec.value), i.pmi)
                 for cr in run.cases for v, i in cr.rows)
    assert [w[:3] for w in want] == [g[:3] for g in got]
    for (*_, pw), (*_, pg) in zip(want, got, strict=True):
        assert (pw is None) == (pg is None)
        if pw is not None:
            assert pg == pytest.approx(pw, rel=1e-12)
