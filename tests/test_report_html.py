"""``aeroride report RUN_DIR``: one self-contained HTML page of a run.

The page is read back with the standard library's :mod:`html.parser`, independently
of the code that wrote it.
"""

from __future__ import annotations

import base64
import csv
import io
from html.parser import HTMLParser
from pathlib import Path

import pytest
from click.testing import Result
from typer.testing import CliRunner

from aeroride_cli.cli import app

FAST = ["--speed-step", "10"]


class Page(HTMLParser):
    """Images, links, scripts and tables (header row and body rows) of a page."""

    def __init__(self) -> None:
        super().__init__()
        self.srcs: list[str] = []
        self.hrefs: list[str] = []
        self.tags: set[str] = set()
        self.tables: list[tuple[str, list[str], list[list[str]]]] = []
        self._heading = ""
        self._in_h3 = False
        self._cell: list[str] | None = None
        self._row: list[str] = []
        self._head: list[str] = []
        self._rows: list[list[str]] = []
        self._in_head = False

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.add(tag)
        a = dict(attrs)
        if a.get("src") is not None:
            self.srcs.append(str(a["src"]))
        if a.get("href") is not None:
            self.hrefs.append(str(a["href"]))
        if tag == "h3":
            self._in_h3, self._heading = True, ""
        elif tag == "table":
            self._head, self._rows = [], []
        elif tag == "thead":
            self._in_head = True
        elif tag == "tr":
            self._row = []
        elif tag in ("td", "th"):
            self._cell = []

    def handle_endtag(self, tag: str) -> None:
        if tag == "h3":
            self._in_h3 = False
        elif tag in ("td", "th") and self._cell is not None:
            self._row.append("".join(self._cell))
            self._cell = None
        elif tag == "tr":
            if self._in_head:
                self._head = self._row
            else:
                self._rows.append(self._row)
        elif tag == "thead":
            self._in_head = False
        elif tag == "table":
            self.tables.append((self._heading, self._head, self._rows))

    def handle_data(self, data: str) -> None:
        if self._in_h3:
            self._heading += data
        if self._cell is not None:
            self._cell.append(data)


def parse(path: Path) -> Page:
    page = Page()
    page.feed(path.read_text(encoding="utf-8"))
    page.close()
    return page


def invoke(*args: str) -> Result:
    return CliRunner().invoke(app, list(args))


@pytest.fixture(scope="module")
def pmi_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("run") / "pmi"
    r = invoke("pmi", "setups/paper/rear-gap-plus.yaml", "--track", "circuit1",
               "--baseline", "f3-baseline", *FAST, "--out", str(out))
    assert r.exit_code == 0, r.output
    return out


def check_page(run: Path) -> None:
    r = invoke("report", str(run))
    assert r.exit_code == 0, r.output
    page = parse(run / "report.html")
    # Nothing is loaded from outside: images are data URIs, links point inside.
    assert page.srcs and all(s.startswith("data:image/png;base64,") for s in page.srcs)
    assert all(h.startswith("#") for h in page.hrefs)
    assert not page.tags & {"script", "link", "iframe", "object", "embed"}
    # Every PNG of the run is embedded, byte for byte.
    embedded = {base64.b64decode(s.split(",", 1)[1]) for s in page.srcs}
    pngs = sorted(run.glob("*.png"))
    assert pngs
    for png in pngs:
        assert png.read_bytes() in embedded, png.name
    # Every CSV is a table with its header and its rows.
    csvs = sorted(run.glob("*.csv"))
    assert csvs
    by_heading = {h: (head, rows) for h, head, rows in page.tables}
    for path in csvs:
        data = list(csv.reader(io.StringIO(path.read_text(encoding="utf-8"))))
        assert path.name in by_heading, path.name
        head, rows = by_heading[path.name]
        assert head == data[0]
        assert rows == data[1:]


def test_pmi_run_page_embeds_every_figure_and_table(pmi_run: Path) -> None:
    check_page(pmi_run)
    text = (pmi_run / "report.html").read_text(encoding="utf-8")
    assert "grid-dependent" in text                         # the run's warnings
    assert "speed_step_kmh" in text                         # the run's settings


def test_sweep_run_page(tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    r = invoke("sweep", "--param", "front_gap", "--values", "0,2", "--track", "circuit1",
               "-j", "1", "-q", *FAST, "--out", str(out))
    assert r.exit_code == 0, r.output
    check_page(out)


def test_a_users_report_html_is_never_overwritten(pmi_run: Path, tmp_path: Path) -> None:
    run = tmp_path / "copy"
    run.mkdir()
    for f in pmi_run.glob("*.csv"):
        (run / f.name).write_bytes(f.read_bytes())
    mine = run / "report.html"
    mine.write_text("<p>my notes</p>", encoding="utf-8")
    r = invoke("report", str(run))
    assert r.exit_code == 1
    assert "report.html" in r.stderr and "Traceback" not in r.output
    assert mine.read_text(encoding="utf-8") == "<p>my notes</p>"
    mine.unlink()
    assert invoke("report", str(run)).exit_code == 0
    assert invoke("report", str(run)).exit_code == 0        # its own page is rewritten
    mine.write_text(mine.read_text(encoding="utf-8") + "<!-- edited -->", encoding="utf-8")
    assert invoke("report", str(run)).exit_code == 1
    assert mine.read_text(encoding="utf-8").endswith("<!-- edited -->")


def test_not_a_run_directory_exits_2(tmp_path: Path) -> None:
    r = invoke("report", str(tmp_path / "missing"))
    assert r.exit_code == 2 and "RUN_DIR" in r.stderr
    r = invoke("report", str(tmp_path))
    assert r.exit_code == 2 and "no JSON, CSV or PNG" in r.stderr


def test_sweep_and_batch_report_flag(tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    r = invoke("sweep", "--param", "rear_gap", "--values", "6,8", "--track", "circuit1",
               "-j", "1", "-q", *FAST, "--report", "--out", str(out))
    assert r.exit_code == 0, r.output
    page = parse(out / "report.html")
    assert len(page.srcs) == len(list(out.glob("*.png")))
    manifest = tmp_path / "m.yaml"
    manifest.write_text("settings:\n  speed_step: 10\ncars: [f3-baseline]\n"
                        "tracks: [circuit1]\nsweeps:\n  - param: rear_gap\n"
                        "    values: [6, 8]\n", encoding="utf-8")
    out = tmp_path / "batch"
    r = invoke("batch", str(manifest), "-j", "1", "-q", "--report", "--out", str(out))
    assert r.exit_code == 0, r.output
    headings = [h for h, _, _ in parse(out / "report.html").tables]
    assert "batch.csv" in headings


@pytest.mark.parametrize("args", [["sweep", "--param", "rear_gap", "--report"],
                                  ["paper", "--report"]])
def test_report_flag_needs_out(args: list[str]) -> None:
    r = invoke(*args)
    assert r.exit_code == 2 and "--report" in r.stderr and "--out" in r.stderr
