"""One self-contained HTML page of a run directory, for sharing with a team.

:func:`run_report` reads the files an aeroride command wrote into an output directory
and returns one HTML document: the settings, warnings and other keys of every JSON
file, every CSV file as a table (with its header), every PNG embedded as a base64
``data:`` URI. The page loads nothing from outside (no scripts, style sheets, fonts
or links), so it can be mailed or archived on its own. Standard library only.
"""

from __future__ import annotations

import base64
import csv
import html
import io
import json
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from aeroride_cli.errors import InputError

__all__ = ["REPORT_NAME", "TABLE_ROW_LIMIT", "run_files", "run_report"]

#: The page written into the run directory.
REPORT_NAME = "report.html"
#: Most rows of one CSV shown; longer tables are cut there (and the page says so).
TABLE_ROW_LIMIT = 2000
#: Marks a page as aeroride's own.
GENERATOR = "aeroride report"

_STYLE = """
body { font-family: sans-serif; margin: 2em auto; max-width: 1400px; color: #222;
       padding: 0 1em; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; border-bottom: 1px solid #ccc;
     margin-top: 2em; } h3 { font-size: 1.05em; }
table { border-collapse: collapse; font-size: 0.85em; margin: 0.5em 0 1em 0; }
th, td { border: 1px solid #ccc; padding: 2px 6px; text-align: right; }
th { background: #f0f0f0; position: sticky; top: 0; }
td.text, th.text { text-align: left; }
.scroll { max-height: 480px; overflow: auto; display: inline-block; }
figure { margin: 1em 0; } img { max-width: 100%; height: auto; border: 1px solid #eee; }
figcaption { font-size: 0.85em; color: #555; }
ul.warnings li { color: #8a4b00; }
.note { font-size: 0.85em; color: #555; }
"""


def run_files(directory: Path) -> list[Path]:
    """The JSON, CSV and PNG files of a run directory, sorted by name.

    Hidden files and directories (aeroride's records, point stores) and an earlier
    report are left out; files one directory down (a command writing figures into a
    sub-directory) are included.
    """
    found = []
    for path in sorted(directory.rglob("*")):
        rel = path.relative_to(directory)
        if any(part.startswith(".") for part in rel.parts) or len(rel.parts) > 2:
            continue
        if path.is_file() and path.suffix.lower() in (".json", ".csv", ".png") \
                and rel.as_posix() != REPORT_NAME:
            found.append(path)
    return found


def _e(value: Any) -> str:
    return html.escape(str(value), quote=True)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _table(header: list[str], rows: Iterable[list[Any]]) -> str:
    body = []
    for row in rows:
        cells = []
        for v in row:
            text = "" if v is None else str(v)
            cls = "" if _is_number(text) else ' class="text"'
            cells.append(f"<td{cls}>{_e(text)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    head = "".join(f'<th class="text">{_e(h)}</th>' for h in header)
    return (f'<div class="scroll"><table><thead><tr>{head}</tr></thead>'
            f'<tbody>{"".join(body)}</tbody></table></div>')


def _csv_section(path: Path, name: str) -> str:
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        return f'<p class="note">{_e(name)}: not readable ({_e(exc)})</p>'
    reader = csv.reader(io.StringIO(text))
    header = next(reader, [])
    rows = list(reader)
    note = ""
    if len(rows) > TABLE_ROW_LIMIT:
        note = (f'<p class="note">first {TABLE_ROW_LIMIT} of {len(rows)} rows; the whole '
                f'table is in {_e(name)}</p>')
        rows = rows[:TABLE_ROW_LIMIT]
    return (f'<h3 id="{_e(name)}">{_e(name)}</h3>{note}'
            f'<p class="note">{len(rows)} rows</p>{_table(header, rows)}')


def _flat(obj: Any, prefix: str = "") -> list[tuple[str, Any]]:
    """Dotted keys of nested mappings; lists of plain values joined."""
    if isinstance(obj, Mapping):
        out: list[tuple[str, Any]] = []
        for k, v in obj.items():
            out += _flat(v, f"{prefix}.{k}" if prefix else str(k))
        return out
    if isinstance(obj, list):
        if all(not isinstance(x, (Mapping, list)) for x in obj):
            return [(prefix, ", ".join("null" if x is None else str(x) for x in obj))]
        if all(isinstance(x, Mapping) for x in obj) and len(obj) <= 20:
            out = []
            for i, x in enumerate(obj):
                out += _flat(x, f"{prefix}[{i}]")
            return out
        return [(prefix, f"{len(obj)} entries")]
    return [(prefix, "null" if obj is None else obj)]


def _rows_table(doc: Mapping[str, Any]) -> str:
    rows = doc.get("rows")
    if not isinstance(rows, list) or not rows or not all(isinstance(r, Mapping) for r in rows):
        return ""
    columns = doc.get("columns")
    header = ([str(c) for c in columns] if isinstance(columns, list)
              else list(dict.fromkeys(k for r in rows for k in r)))
    shown = rows[:TABLE_ROW_LIMIT]
    return _table(header, [[_cell(r.get(h)) for h in header] for r in shown])


def _cell(v: Any) -> Any:
    if isinstance(v, (Mapping, list)):
        return json.dumps(v)
    if isinstance(v, float):
        return f"{v:.6g}"
    return "" if v is None else v


def _json_section(path: Path, name: str, has_csv: bool) -> tuple[str, list[str]]:
    """The section of one JSON file and its warnings."""
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        return f'<p class="note">{_e(name)}: not readable ({_e(exc)})</p>', []
    if not isinstance(doc, Mapping):
        return f'<h3 id="{_e(name)}">{_e(name)}</h3>' + _table(["value"], [[json.dumps(doc)]]), []
    warnings = [str(w) for w in doc.get("warnings", []) or []] \
        if isinstance(doc.get("warnings", []), list) else []
    parts = [f'<h3 id="{_e(name)}">{_e(name)}</h3>']
    settings = doc.get("settings")
    if isinstance(settings, Mapping):
        parts.append("<h4>settings</h4>" + _table(["setting", "value"],
                                                   [[k, _cell(v)] for k, v in _flat(settings)]))
    rest = {k: v for k, v in doc.items() if k not in ("settings", "warnings", "rows", "columns")}
    if rest:
        parts.append("<h4>results and inputs</h4>"
                     + _table(["key", "value"], [[k, _cell(v)] for k, v in _flat(rest)]))
    if warnings:
        parts.append('<h4>warnings</h4><ul class="warnings">'
                     + "".join(f"<li>{_e(w)}</li>" for w in warnings) + "</ul>")
    if not has_csv:
        table = _rows_table(doc)
        if table:
            parts.append("<h4>rows</h4>" + table)
    return "".join(parts), warnings


def _png_section(path: Path, name: str) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return (f'<figure id="{_e(name)}"><img alt="{_e(name)}" '
            f'src="data:image/png;base64,{data}"><figcaption>{_e(name)}</figcaption>'
            "</figure>")


def run_report(directory: str | Path, title: str | None = None) -> str:
    """The HTML page of a run directory.

    Parameters
    ----------
    directory : path-like
        An aeroride output directory (``--out DIR`` of any command).
    title : str, optional
        Page heading; default ``aeroride run DIR-NAME``.

    Returns
    -------
    str
        A complete HTML5 document with no external resources.

    Raises
    ------
    InputError
        When ``directory`` is not a directory or holds no JSON, CSV or PNG file.
    """
    from aeroride_cli import __version__

    d = Path(directory).expanduser()
    if not d.is_dir():
        raise InputError(f"{d} is not a directory (expected the --out directory of an "
                         "aeroride command)", key="RUN_DIR")
    files = run_files(d)
    if not files:
        raise InputError(f"{d} holds no JSON, CSV or PNG file of an aeroride run",
                         key="RUN_DIR")
    names = {f: f.relative_to(d).as_posix() for f in files}
    stems = {f.with_suffix("") for f in files if f.suffix.lower() == ".csv"}
    heading = title or f"aeroride run {d.resolve().name}"
    summary: list[str] = []
    warnings: list[str] = []
    for f in files:
        if f.suffix.lower() == ".json":
            text, found = _json_section(f, names[f], f.with_suffix("") in stems)
            summary.append(text)
            warnings += [w for w in found if w not in warnings]
    tables = [_csv_section(f, names[f]) for f in files if f.suffix.lower() == ".csv"]
    figures = [_png_section(f, names[f]) for f in files if f.suffix.lower() == ".png"]
    toc = "".join(f'<li><a href="#{_e(names[f])}">{_e(names[f])}</a></li>' for f in files)
    warn = ('<ul class="warnings">' + "".join(f"<li>{_e(w)}</li>" for w in warnings)
            + "</ul>") if warnings else "<p>none</p>"
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f'<meta name="generator" content="{GENERATOR} {_e(__version__)}">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{_e(heading)}</title><style>{_STYLE}</style></head><body>",
        f"<h1>{_e(heading)}</h1>",
        f'<p class="note">Written by aeroride {_e(__version__)} from the files of '
        f"{_e(d.resolve())}.</p>",
        f"<h2>Files</h2><ul>{toc}</ul>",
        f"<h2>Warnings</h2>{warn}",
    ]
    if summary:
        parts.append("<h2>Settings and results</h2>" + "".join(summary))
    if figures:
        parts.append("<h2>Figures</h2>" + "".join(figures))
    if tables:
        parts.append("<h2>Tables</h2>" + "".join(tables))
    parts.append("</body></html>\n")
    return "\n".join(parts)
