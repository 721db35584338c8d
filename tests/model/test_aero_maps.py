"""Aerobalance and pitch-moment maps, and the V -> 0 limit of the aero terms.

Reference: the definitions of paper eqs. 10-11 / docs/model.md:
``AB = 1 + C_m / C_z``, ``C_m = (AB - 1) C_z``, and dynamic pressure ``q = rho V^2/2``
(every aero force and moment, and the induced-angle damping ``q S (L/V) ~ V``, vanish
at V = 0).
"""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np
import pytest

from aeroride_cli.model.car import Poly2
from aeroride_cli.model.linearise import linearize
from aeroride_cli.model.modes import modal_analysis
from aeroride_cli.model.response import frequency_response, variance_density
from aeroride_cli.model.trim import TrimResult, find_operating_point
from tests import cars
from tests.cars import f3_like
from tests.model.helpers import no_aero

GD0_C = 256e-6


def ab_equivalent(cm: Poly2, cz0: float) -> Poly2:
    """The ``ab`` map equal to ``cm`` for a constant ``C_z = cz0``: ``AB = 1 + C_m/C_z``."""
    return Poly2(1.0 + cm.c0 / cz0, cm.hf / cz0, cm.hr / cz0, cm.hf2 / cz0, cm.hr2 / cz0,
                 cm.hfhr / cz0)


@pytest.mark.parametrize("reference", ["road", "inertial"])
def test_paper_eq10_aerobalance_map_equivalent_to_pitch_moment_map(reference: str) -> None:
    """Paper eqs. 10-11: with constant ``C_z = c0``, ``ab = 1 + cm/c0`` coefficient by
    coefficient is the same car. Trim, A, B, C, D and variance density agree to 1e-10."""
    base = cars.test_aero(reference)
    cz0 = 2.8
    cz = Poly2(c0=cz0)
    assert base.cm is not None
    with_cm = f3_like(reference).replace(aero=replace(base, cz=cz))
    with_ab = with_cm.replace(aero=replace(base, cz=cz, cm=None, ab=ab_equivalent(base.cm, cz0)))
    assert with_ab.aero.cm is None and with_ab.aero.ride_height_reference == reference
    speeds = np.linspace(0.0, 235 / 3.6, 20)
    t_cm = find_operating_point(with_cm, speeds)
    t_ab = find_operating_point(with_ab, speeds)
    assert np.all(t_cm.valid)
    for name in TrimResult.__dataclass_fields__:
        a, b = getattr(t_cm, name), getattr(t_ab, name)
        if a.dtype == bool:
            np.testing.assert_array_equal(a, b, err_msg=name)
        else:
            np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-15, err_msg=name)
    m_cm, m_ab = linearize(with_cm, t_cm), linearize(with_ab, t_ab)
    for name in ("A", "B", "C", "D"):
        a, b = getattr(m_cm, name), getattr(m_ab, name)
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-10 * np.max(np.abs(a)),
                                   err_msg=name)
    v_cm = variance_density(m_cm, GD0_C)
    v_ab = variance_density(m_ab, GD0_C)
    assert np.all(v_cm[1:, m_cm.output_index("pitch_moment")] > 0)
    np.testing.assert_allclose(v_cm, v_ab, rtol=1e-10, atol=0.0)


def test_dynamic_pressure_v0_limit_no_division_by_zero() -> None:
    """``q = rho V^2 / 2`` and ``q S L/V``: at V = 0 the aero terms vanish exactly.

    tests.cars.f3_like() (aero on) trimmed, linearised, analysed and integrated at
    0 and 1e-6 m/s with floating-point errors raised and warnings as errors; at V = 0
    A and B equal those of the same car without aero, the aero outputs have no
    dynamics, and the variance density is 0. At 1e-6 m/s they differ by O(V).
    """
    car = f3_like()
    speeds = np.array([0.0, 1e-6])
    with warnings.catch_warnings(), np.errstate(all="raise"):
        warnings.simplefilter("error")
        trim = find_operating_point(car, speeds)
        model = linearize(car, trim)
        modes = modal_analysis(model, car.a, car.b)
        h = frequency_response(model, np.array([0.5, 5.0, 50.0]))
        var = variance_density(model, GD0_C)
        bare = car.replace(aero=no_aero())
        t_bare = find_operating_point(bare, speeds)
        m_bare = linearize(bare, t_bare)
    for arr in (model.A, model.B, model.C, model.D, modes.frequency, h, var):
        assert np.all(np.isfinite(arr))
    np.testing.assert_array_equal(trim.travel_front[0], 0.0)
    np.testing.assert_array_equal(trim.downforce[0], 0.0)
    np.testing.assert_array_equal(model.A[0], m_bare.A[0])
    np.testing.assert_array_equal(model.B[0], m_bare.B[0])
    pm = model.output_index("pitch_moment")
    np.testing.assert_array_equal(model.C[0, pm], 0.0)
    np.testing.assert_array_equal(model.D[0, pm], 0.0)
    np.testing.assert_array_equal(var[0], 0.0)
    # O(V) at 1e-6 m/s: the induced-angle damping q S L/V = rho S L V/2.
    scale = np.max(np.abs(m_bare.A[1]))
    assert np.max(np.abs(model.A[1] - m_bare.A[1])) < 1e-3 * scale
