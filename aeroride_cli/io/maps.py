"""Measured aero-map tables and bump-stop curves -> fits (:mod:`aeroride_cli.fit`).

Reads the CSV (:func:`aeroride_cli.io.tables.read_table`) and fits it; every refusal
names the file, and where it can the row and the column.
"""

from __future__ import annotations

from pathlib import Path

from aeroride_cli.fit import (
    AERO_COLUMNS,
    AERO_MOMENT_COLUMNS,
    BUMP_COLUMNS,
    AeroFit,
    BumpStopFit,
    fit_aero,
    fit_bump_stop,
)
from aeroride_cli.io.tables import read_table

__all__ = ["read_aero_fit", "read_bump_stop_fit"]


def read_aero_fit(path: str | Path, degree: int = 2, form: str | None = None) -> AeroFit:
    """Read an aero-map table and fit it (:func:`aeroride_cli.fit.fit_aero`).

    Parameters
    ----------
    path : str or Path
        CSV with ``front_ride_height_mm``, ``rear_ride_height_mm``, ``cz`` and ``cm``
        or ``ab`` (or both).
    degree : {2, 3}
    form : {'cm', 'ab'}, optional

    Raises
    ------
    InputError
    """
    table = read_table(path, AERO_COLUMNS, AERO_MOMENT_COLUMNS, what="aero map")
    cols = table.columns
    if "cm" not in cols and "ab" not in cols:
        from aeroride_cli.errors import InputError

        raise InputError(f"missing column cm or ab (the header has: {', '.join(table.header)}; "
                         "an aero map needs front_ride_height_mm, rear_ride_height_mm, cz and "
                         "cm or ab)", source=table.source)
    return fit_aero(cols["front_ride_height_mm"], cols["rear_ride_height_mm"], cols["cz"],
                    cols.get("cm"), cols.get("ab"), degree=degree, form=form,
                    lines=[int(x) for x in table.lines], source=table.source)


def read_bump_stop_fit(path: str | Path) -> BumpStopFit:
    """Read a bump-stop curve (``displacement_mm``, ``force_n``) and fit it
    (:func:`aeroride_cli.fit.fit_bump_stop`).

    Raises
    ------
    InputError
    """
    table = read_table(path, BUMP_COLUMNS, what="bump-stop curve")
    return fit_bump_stop(table.columns["displacement_mm"], table.columns["force_n"],
                         lines=[int(x) for x in table.lines], source=table.source)
