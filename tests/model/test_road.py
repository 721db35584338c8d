"""ISO 8608 road roughness.

Reference: ISO 8608:2016, *Mechanical vibration - Road surface profiles - Reporting of
measured data*: displacement PSD ``G_d(n) = G_d(n0) (n/n0)^-w`` with ``n0 = 0.1``
cycles/m, ``w = 2``, and the table of class geometric means ``G_d(n0)``
(A 16, B 64, C 256, D 1024, E 4096, F 16384, G 65536, H 262144, in 1e-6 m^3).
In time at speed V (``f = n V``): ``G(f) = G_d(f/V)/V = G_d(n0) n0^2 V / f^2``, whose
integral over ``[f1, f2]`` is ``G_d(n0) n0^2 V (1/f1 - 1/f2)``.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from aeroride_cli.model import road
from aeroride_cli.model.linearise import LinearModel
from aeroride_cli.model.response import variance_density

ISO8608_TABLE = {"A": 16e-6, "B": 64e-6, "C": 256e-6, "D": 1024e-6, "E": 4096e-6,
                 "F": 16384e-6, "G": 65536e-6, "H": 262144e-6}


@pytest.mark.parametrize(("road_class", "gd0"), sorted(ISO8608_TABLE.items()))
def test_iso8608_2016_class_table(road_class: str, gd0: float) -> None:
    """ISO 8608:2016 class geometric means ``G_d(n0)`` [m^3] and ``n0 = 0.1`` cycles/m."""
    assert road.N0 == 0.1
    assert road.road_class_gd0(road_class) == pytest.approx(gd0, rel=1e-15)
    assert road.road_class_gd0(road_class.lower()) == pytest.approx(gd0, rel=1e-15)


def test_iso8608_unknown_class_rejected() -> None:
    """ISO 8608:2016 defines classes A..H only."""
    with pytest.raises(ValueError):
        road.road_class_gd0("I")


def test_iso8608_spatial_and_temporal_psd_w2() -> None:
    """ISO 8608:2016 ``G_d(n) = G_d(n0)(n/n0)^-2`` and ``G(f) = G_d(n0) n0^2 V / f^2``."""
    gd0 = 256e-6
    n = np.array([0.011, 0.1, 0.37, 2.0, 9.5])
    np.testing.assert_allclose(road.spatial_psd(n, gd0), gd0 * (n / 0.1) ** -2, rtol=1e-14)
    f = np.array([0.1, 1.0, 7.3, 60.0])
    for v in (5.0, 30.0, 65.0):
        np.testing.assert_allclose(road.temporal_psd(f, v, gd0), gd0 * 0.1**2 * v / f**2,
                                   rtol=1e-14)


@pytest.mark.parametrize(("f1", "f2", "speed"), [(0.1, 60.0, 30.0), (0.5, 20.0, 65.0),
                                                  (1e-3, 1e3, 12.0)])
def test_iso8608_band_variance_quadrature(f1: float, f2: float, speed: float) -> None:
    """ISO 8608:2016 w = 2 band variance ``G_d(n0) n0^2 V (1/f1 - 1/f2)``.

    Checked three ways: the closed form, scipy ``quad`` of ``road.temporal_psd``
    (log-substituted for the wide band) and ``road.band_variance``.
    """
    gd0 = 1024e-6
    exact = gd0 * 0.1**2 * speed * (1 / f1 - 1 / f2)
    num, _ = quad(lambda u: road.temporal_psd(np.exp(u), speed, gd0) * np.exp(u),
                  np.log(f1), np.log(f2), epsabs=0.0, epsrel=1e-12, limit=200)
    assert num == pytest.approx(exact, rel=1e-10)
    assert road.band_variance(f1, f2, speed, gd0) == pytest.approx(exact, rel=1e-13)


@pytest.mark.parametrize("speed", [10.0, 30.0, 62.5])
def test_iso8608_road_as_output_has_band_variance(speed: float) -> None:
    """ISO 8608:2016 band variance from ``variance_density`` of a model whose output is
    the front road itself (``C = 0``, ``D_f = 1``, ``D_r = 0``) and of the rear road
    (``D_r = 1``: the delay does not change a variance).

    The tolerance is the quadrature's: segments of end ratio 2 under the ``f^-2``
    weight leave ~1e-8 with a 6-point rule (the issue asks 1e-3 of the index)."""
    n = 1
    A = -np.eye(8)[None]
    B = np.zeros((n, 8, 2))
    C = np.zeros((n, 2, 8))
    D = np.zeros((n, 2, 2))
    D[0, 0, 0] = 1.0
    D[0, 1, 1] = 1.0
    model = LinearModel(np.array([speed]), A, B, C, D, ("road_front", "road_rear"), 2.8)
    gd0 = 256e-6
    exact = gd0 * 0.1**2 * speed * (1 / 0.1 - 1 / 60.0)
    got = variance_density(model, gd0, band=(0.1, 60.0))[0]
    np.testing.assert_allclose(got, exact, rtol=1e-7)
    assert road.band_variance(0.1, 60.0, speed, gd0) == pytest.approx(exact, rel=1e-13)
