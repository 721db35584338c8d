"""aeroride optimise: determinism for a seed with any --jobs, feasibility rules, safe
condition parsing, outputs (best.yaml accepted by pmi), Ctrl-C keeps the history."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from aeroride_cli.cli import app
from aeroride_cli.io import resolve_setup

FAST = ["--speed-step", "10"]
TWO = ["--param", "rear_ride_height=30:44", "--param", "front_ride_height=16:26",
       "--track", "circuit1"]


def run(*args: str | Path) -> Any:
    return CliRunner().invoke(app, [str(a) for a in args])


def _json(r: Any) -> dict[str, Any]:
    assert r.exit_code == 0, r.output
    return json.loads(r.stdout)  # type: ignore[no-any-return]


def test_same_seed_same_history_with_any_jobs() -> None:
    """--jobs 1 and --jobs 2 evaluate the same setups in the same order and pick the
    same best (the population is evaluated as one batch, bit-identical per car)."""
    args = ["optimise", *TWO, *FAST, "--budget", "20", "--seed", "7", "-q", "-f", "json"]
    one = _json(run(*args, "--jobs", "1"))
    two = _json(run(*args, "--jobs", "2"))
    assert one["history"] == two["history"]
    assert one["best"] == two["best"] and one["best"] is not None
    other = _json(run(*args[:-5], "--seed", "8", "-q", "-f", "json", "--jobs", "1"))
    assert other["history"] != one["history"]
    assert one["evaluations"] == len(one["history"]) <= 20


def test_best_is_feasible_lowest_and_best_yaml_is_a_setup(tmp_path: Path) -> None:
    """The best is the lowest objective among feasible rows; its best.yaml, run by
    `aeroride pmi --baseline` the car, gives that objective back (one track)."""
    out = tmp_path / "o"
    doc = _json(run("optimise", *TWO, *FAST, "--budget", "20", "-q", "-f", "json",
                    "--constraint", "cpl_variation_front_normalised<=1.02", "--out", out))
    feasible = [h for h in doc["history"] if h["feasible"]]
    assert feasible
    assert doc["best"]["objective"] == min(h["objective"] for h in feasible)
    for h in doc["history"]:
        if h["feasible"]:
            assert h["circuit 1:cpl_variation_front_normalised"] <= 1.02
    for name in ("best.yaml", "optimise_history.csv", "optimise.json", "optimise.png"):
        assert (out / name).is_file(), name
    pmi = _json(run("pmi", out / "best.yaml", "--track", "circuit1", *FAST, "--baseline",
                    resolve_setup(None), "-f", "json"))
    assert pmi["pmi_normalised"] == pytest.approx(doc["best"]["objective"], rel=1e-9)
    lines = (out / "optimise_history.csv").read_text().splitlines()
    assert len(lines) == 1 + doc["evaluations"]


def test_refused_setups_are_infeasible_not_errors() -> None:
    """A rear bump-stop gap range reaching below zero: those setups are refused by the
    setup validation, recorded as infeasible, and the run still finds a best."""
    doc = _json(run("optimise", "--param", "rear_gap=-6:8", "--track", "circuit1", *FAST,
                    "--budget", "16", "-q", "-f", "json"))
    refused = [h for h in doc["history"] if h["reason"].startswith("refused")]
    assert refused and all(not h["feasible"] for h in refused)
    assert doc["best"]["params"]["rear_gap"] >= 0


def test_no_feasible_setup_exits_1_with_the_history(tmp_path: Path) -> None:
    r = run("optimise", *TWO, *FAST, "--budget", "10", "-q", "--constraint",
            "min_clearance_front>=1000", "--out", tmp_path / "o")
    assert r.exit_code == 1 and "no feasible setup" in r.output
    assert (tmp_path / "o" / "optimise_history.csv").is_file()
    assert not (tmp_path / "o" / "best.yaml").exists()


@pytest.mark.parametrize(("args", "key"), [
    (["--constraint", "pmi_normalised<=__import__('os').system('x')"], "--constraint"),
    (["--constraint", "lap_time<=1"], "--constraint"),
    (["--constraint", "pmi_normalised==1"], "--constraint"),
    (["--objective", "min_clearance_front"], "--objective"),
    (["--objective", "speed"], "--objective"),
    (["--param", "rear_ride_height=44:30"], "--param"),
    (["--param", "nonsense=1:2"], "--param"),
    (["--budget", "1"], "--budget"),
])
def test_bad_options_exit_2(args: list[str], key: str) -> None:
    r = run("optimise", *TWO, *FAST, "-q", *args)
    assert r.exit_code == 2, r.output
    assert key in r.output and "Traceback" not in r.output


def test_out_never_over_an_input(tmp_path: Path) -> None:
    setup = tmp_path / "best.yaml"
    setup.write_text(Path(resolve_setup(None)).read_text())
    r = run("optimise", setup, *TWO, *FAST, "--budget", "10", "-q", "--out", tmp_path)
    assert r.exit_code == 1 and "input" in r.output
    assert setup.read_text() == Path(resolve_setup(None)).read_text()


def test_ctrl_c_keeps_history_and_prints_best(tmp_path: Path,
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    """An interrupt in the third batch: exit 130, the history of the first two batches
    on disk, the best so far on stderr and in best.yaml."""
    from aeroride_cli import optimise

    real = optimise.Evaluator.batch
    calls = {"n": 0}

    def batch(self: Any, points: Any) -> Any:
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return real(self, points)

    monkeypatch.setattr(optimise.Evaluator, "batch", batch)
    out = tmp_path / "o"
    r = run("optimise", *TWO, *FAST, "--budget", "40", "-q", "--out", out)
    assert r.exit_code == 130, r.output
    assert "best (evaluation" in r.output and "interrupted" in r.output
    rows = (out / "optimise_history.csv").read_text().splitlines()
    assert len(rows) == 1 + 20                       # two populations of 10
    assert (out / "best.yaml").is_file()
