"""Benchmark: fitting measured tables and loading a setup that names them.

Times (best and median of ``--repeat`` runs, this process):
- reading and fitting a 200-point aero-map table (degree 3, cz and cm);
- fitting a bump-stop curve;
- ``load_setup`` of the bundled ``f3-measured`` (aero map + rear bump-stop curve) minus
  ``load_setup`` of ``f3-baseline`` (same car, coefficients written out).

Usage::

    python bench/bench_fit.py [--repeat 20]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from aeroride_cli.io import load_setup, resolve_setup
from aeroride_cli.io.maps import read_aero_fit, read_bump_stop_fit

CURVE = Path(__file__).resolve().parent.parent / "setups" / "measured" / "f3-rear-bump-stop.csv"


def timed(fn: Callable[[], object], repeat: int) -> tuple[float, float]:
    """(best, median) wall time of ``fn`` in ms."""
    t = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        t.append(time.perf_counter() - t0)
    return min(t) * 1e3, statistics.median(t) * 1e3


def table_200(path: Path) -> None:
    rng = np.random.default_rng(0)
    hf, hr = np.meshgrid(np.linspace(6, 30, 10), np.linspace(5, 41, 20))
    hf, hr = hf.ravel(), hr.ravel()
    cz = 3.4 + 0.006 * hf + 0.03 * hr - 0.0008 * hr**2 + 5e-6 * (hr - 23) ** 3
    cm = -2.1 - 0.009 * hf - 0.027 * hr + 0.0008 * hr**2
    cz *= 1 + 0.003 * rng.standard_normal(hf.size)
    rows = [f"{a:.2f},{b:.2f},{c:.6f},{d:.6f}" for a, b, c, d in zip(hf, hr, cz, cm, strict=True)]
    path.write_text("front_ride_height_mm,rear_ride_height_mm,cz,cm\n" + "\n".join(rows) + "\n")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=20)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        table = Path(tmp) / "map200.csv"
        table_200(table)
        b, m = timed(lambda: read_aero_fit(table, 3), args.repeat)
        print(f"read + fit 200-point aero map (degree 3): best {b:.2f} ms, median {m:.2f} ms")
    b, m = timed(lambda: read_bump_stop_fit(CURVE), args.repeat)
    print(f"read + fit 15-point bump-stop curve: best {b:.2f} ms, median {m:.2f} ms")
    measured, baseline = resolve_setup("f3-measured"), resolve_setup(None)
    bm, mm = timed(lambda: load_setup(measured), args.repeat)
    bb, mb = timed(lambda: load_setup(baseline), args.repeat)
    print(f"load_setup f3-measured: best {bm:.2f} ms, median {mm:.2f} ms; f3-baseline: best "
          f"{bb:.2f} ms, median {mb:.2f} ms; added by the tables: {mm - mb:.2f} ms (median)")


if __name__ == "__main__":
    main()
