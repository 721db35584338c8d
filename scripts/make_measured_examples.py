#!/usr/bin/env python
"""Write the synthetic measured-data examples bundled in setups/measured/ and tracks/.

SYNTHETIC DATA, not measurements: the aero map table is the bundled F3 baseline's
quadratic map (setups/f3-baseline.yaml) plus a cubic diffuser-stall term on the rear
axle load and 0.3 % multiplicative noise; the bump-stop curve is the baseline's rear
bump-stop polynomial plus noise of 0.05 % of full scale; the lap speed trace
(tracks/example-lap-trace.csv) is a point-mass lap of an invented 3.3 km circuit
(acceleration limited by drag, braking at 3 g, corners at fixed speeds), sampled at
10 Hz. Seeded, so a rerun writes the same files::

    python scripts/make_measured_examples.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from aeroride_cli.io import load_setup, resolve_setup

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "setups" / "measured"
TRACKS = ROOT / "tracks"
#: The invented circuit: (straight length before the corner [m], corner speed [km/h]).
CORNERS = ((420, 95), (260, 140), (150, 70), (610, 175), (330, 115), (200, 85), (540, 150),
           (280, 100), (500, 130))
#: Cubic stall term on the rear axle load (C_z gains it, C_m loses it). [per mm^3]
STALL = 5e-6
STALL_AT = 23.0  # [mm] rear ride height of the inflection
NOISE = 0.003
SEED = 20170101


def main() -> None:
    car = load_setup(resolve_setup(None))
    rng = np.random.default_rng(SEED)
    assert car.aero.cm is not None
    cz_mm, cm_mm = car.aero.cz.to_mm(), car.aero.cm.to_mm()
    hf, hr = np.meshgrid(np.linspace(6.0, 30.0, 11), np.linspace(5.0, 41.0, 11), indexing="ij")
    hf, hr = hf.ravel(), hr.ravel()

    def poly(c: dict[str, float]) -> np.ndarray:
        return (c["c0"] + c["hf"] * hf + c["hr"] * hr + c["hf2"] * hf**2 + c["hr2"] * hr**2
                + c["hfhr"] * hf * hr)

    stall = STALL * (hr - STALL_AT) ** 3
    cz = (poly(cz_mm) + stall) * (1 + NOISE * rng.standard_normal(hf.size))
    cm = (poly(cm_mm) - stall) * (1 + NOISE * rng.standard_normal(hf.size))
    OUT.mkdir(parents=True, exist_ok=True)
    lines = [
        "# SYNTHETIC aero map, not measured: the aeroride F3 baseline's map plus a cubic",
        "# diffuser-stall term and 0.3 % noise (scripts/make_measured_examples.py).",
        "# Ride heights in mm at the axles; cz = C_z S and cm = C_m S with S = 1 m^2.",
        "front_ride_height_mm,rear_ride_height_mm,cz,cm",
    ]
    lines += [f"{a:.2f},{b:.2f},{c:.6f},{d:.6f}" for a, b, c, d in zip(hf, hr, cz, cm,
                                                                        strict=True)]
    (OUT / "f3-aero-map.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")

    a1, a2, a3, a4 = (c / s for c, s in zip(car.rear.bump_coefficients,
                                            (1e3, 1e6, 1e9, 1e12), strict=True))
    x = np.linspace(0.0, 14.0, 15)
    force = x * (a1 + x * (a2 + x * (a3 + x * a4)))
    force += 0.0005 * force.max() * rng.standard_normal(x.size) * (x > 0)
    lines = [
        "# SYNTHETIC bump-stop curve, not measured: the aeroride F3 baseline's rear bump",
        "# stop plus noise (scripts/make_measured_examples.py). Compression at the spring.",
        "displacement_mm,force_n",
    ]
    lines += [f"{a:.1f},{b:.2f}" for a, b in zip(x, force, strict=True)]
    (OUT / "f3-rear-bump-stop.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")


def lap_trace() -> tuple[np.ndarray, np.ndarray]:
    """Time [s] and speed [km/h] at 10 Hz of a point-mass lap of :data:`CORNERS`."""
    ds = 1.0
    limits: list[float] = []
    for straight, corner in CORNERS:
        limits += [1e9] * int(straight / ds) + [corner / 3.6] * 40   # 40 m of corner
    vlim = np.array(limits)
    n = vlim.size
    v = np.empty(n)
    v[0] = vlim[-1]
    vmax, a0, brake = 61.0, 9.0, 3.0 * 9.80665
    for i in range(1, n):    # accelerate, drag-limited towards vmax
        a = a0 * max(0.0, 1 - (v[i - 1] / vmax) ** 2)
        v[i] = min(vlim[i], np.sqrt(v[i - 1] ** 2 + 2 * a * ds))
    for _ in range(2):       # brake into every corner (twice: the lap wraps)
        for i in range(n - 2, -1, -1):
            v[i] = min(v[i], np.sqrt(v[i + 1] ** 2 + 2 * brake * ds))
        v[-1] = min(v[-1], np.sqrt(v[0] ** 2 + 2 * brake * ds))
    t = np.concatenate([[0.0], np.cumsum(2 * ds / (v[1:] + v[:-1]))])
    ts = np.arange(0.0, t[-1], 0.1)
    return ts, np.interp(ts, t, v) * 3.6


def write_trace() -> None:
    t, v = lap_trace()
    lines = [
        "# SYNTHETIC lap speed trace, not logged: a point-mass lap of an invented 3.3 km",
        "# circuit at 10 Hz (scripts/make_measured_examples.py).",
        "time_s,speed_kmh",
    ]
    lines += [f"{a:.1f},{b:.2f}" for a, b in zip(t, v, strict=True)]
    (TRACKS / "example-lap-trace.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
    write_trace()
