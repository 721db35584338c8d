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
