"""ISO 8608 road roughness: class levels, spatial and temporal PSD, band variance (docs/model.md).

References
----------
.. [1] ISO 8608:2016, Mechanical vibration - Road surface profiles - Reporting of
   measured data, Table 1 (geometric means of the classes).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

#: Reference spatial frequency of ISO 8608. [cycles/m]
N0 = 0.1

#: Geometric-mean displacement PSD ``G_d(n0)`` of each class. [m^3]
ISO8608_GD0: dict[str, float] = {
    "A": 16e-6, "B": 64e-6, "C": 256e-6, "D": 1024e-6,
    "E": 4096e-6, "F": 16384e-6, "G": 65536e-6, "H": 262144e-6,
}


def road_class_gd0(road_class: str) -> float:
    """``G_d(n0)`` of an ISO 8608 class. [m^3]

    Raises
    ------
    ValueError
        For a class that is not A..H.
    """
    key = road_class.strip().upper()
    if key not in ISO8608_GD0:
        raise ValueError(f"road class must be one of A..H, got {road_class!r}")
    return ISO8608_GD0[key]


def spatial_psd(n: ArrayLike, gd0: float, waviness: float = 2.0) -> FloatArray:
    """Spatial displacement PSD ``G_d(n) = G_d(n0) (n/n0)^-w``. [m^3]

    Parameters
    ----------
    n : array_like
        Spatial frequency. [cycles/m]
    gd0 : float
        ``G_d(n0)``. [m^3]
    waviness : float
        Exponent ``w``. [-]
    """
    return gd0 * (np.asarray(n, dtype=float) / N0) ** (-waviness)


def temporal_psd(f: ArrayLike, speed: float | ArrayLike, gd0: float,
                 waviness: float = 2.0) -> FloatArray:
    """One-sided temporal displacement PSD seen by a wheel, ``G_d(f/V)/V``. [m^2/Hz]

    Parameters
    ----------
    f : array_like
        Frequency. [Hz]
    speed : float or array_like
        Vehicle speed, broadcast against ``f``. [m/s]
    gd0 : float
        ``G_d(n0)``. [m^3]
    """
    v = np.asarray(speed, dtype=float)
    return spatial_psd(np.asarray(f, dtype=float) / v, gd0, waviness) / v


def band_variance(f1: float, f2: float, speed: float, gd0: float) -> float:
    """Road displacement variance between ``f1`` and ``f2`` for ``w = 2``. [m^2]

    ``integral G_d(n0) n0^2 V / f^2 df = G_d(n0) n0^2 V (1/f1 - 1/f2)``.
    """
    return gd0 * N0**2 * speed * (1.0 / f1 - 1.0 / f2)
