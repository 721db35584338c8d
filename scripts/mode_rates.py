#!/usr/bin/env python
"""Secant and tangent suspension rates of a car at its trim, against its mode frequencies.

A mode frequency of the linear model is set by the stiffness of the linearisation at the
trim: the tangent rate ``dF/dx`` of spring plus bump stop at the trim travel (in series
with the tyre), not the secant rate ``F(x) / x`` from static. A progressive bump stop that
is engaged makes the two very different. For each speed this prints, per corner and per
axle, the suspension travel, the secant and the tangent wheel rate, the tangent ride rate
(tangent wheel rate in series with the tyre), the uncoupled bounce frequency of the
axle's share of the sprung mass on the secant and on the tangent ride rate, and the
model's front-end and rear-end bounce frequencies (``aeroride modes``).

The uncoupled numbers ignore the pitch coupling and the aerodynamic stiffness; they are
there to show which rate the model's frequency follows, not to replace it.

Usage::

    python scripts/mode_rates.py                          # the bundled car
    python scripts/mode_rates.py my-car.yaml --speeds 70,100,150,230
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from aeroride_cli import paper  # noqa: E402
from aeroride_cli.analysis import modes  # noqa: E402
from aeroride_cli.io import load_setup, resolve_setup  # noqa: E402
from aeroride_cli.model.suspension import wheel_force  # noqa: E402

KMH = 3.6


def rate_table(car_path: str | None, speeds_kmh: list[float]) -> str:
    """The table (Markdown) of rates and frequencies at the given speeds."""
    car = load_setup(resolve_setup(car_path))
    settings = paper.paper_settings()
    res = modes(car, settings)
    tr = res.trim
    v = tr.speed * KMH
    m_corner = {"front": car.sprung_mass * car.b / car.wheelbase / 2,
                "rear": car.sprung_mass * car.a / car.wheelbase / 2}
    lines = [f"car: {car.name}; sprung mass per corner front {m_corner['front']:.1f} kg, "
             f"rear {m_corner['rear']:.1f} kg", "",
             "| km/h | axle | travel mm | secant N/mm | tangent N/mm | tyre N/mm "
             "| ride rate N/mm | f secant Hz | f tangent Hz | model bounce Hz |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for kmh in speeds_kmh:
        i = int(np.argmin(abs(v - kmh)))
        for side, j, axle in (("front", 0, car.front), ("rear", 1, car.rear)):
            x = float(getattr(tr, f"travel_{side}")[i])
            k_t = float(getattr(tr, f"wheel_rate_{side}")[i]) / 2.0      # per corner [N/m]
            f_x = float(wheel_force(x, axle)) / 2.0                      # per corner [N]
            k_s = f_x / x if x > 1e-9 else k_t
            kt = axle.tyre_rate / 2.0
            ride = k_t * kt / (k_t + kt)
            ride_s = k_s * kt / (k_s + kt)
            m = m_corner[side]

            def hz(k: float, m: float = m) -> float:
                return math.sqrt(k / m) / (2 * math.pi)

            lines.append(
                f"| {v[i]:g} | {side} | {1e3 * x:.2f} | {k_s / 1e3:.1f} | {k_t / 1e3:.1f} | "
                f"{kt / 1e3:.1f} | {ride / 1e3:.1f} | {hz(ride_s):.2f} | {hz(ride):.2f} | "
                f"{float(res.modes.frequency[i, j]):.2f} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("car", nargs="?", default=None, help="setup file (default: bundled)")
    ap.add_argument("--speeds", default="0,70,100,150,230", help="km/h, comma separated")
    args = ap.parse_args(argv)
    warnings.filterwarnings("ignore", category=RuntimeWarning)
    print(rate_table(args.car, [float(s) for s in args.speeds.split(",")]), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
