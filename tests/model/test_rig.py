"""The 7-post-rig equivalent (paper section 5) against independent results.

References:
- the aero stiffness: central differences of the axle-load map
  (``aero.axle_loads``) at the trim ride heights;
- the aero damping: central differences of the nonlinear aero loads
  (``halfcar.aero_loads``, induced angle of paper eq. 21) in the body velocity at
  each axle;
- the rig with the full aero springs and dampers: the track linearisation itself
  (whose matrices are checked against finite differences in test_linearisation.py and
  test_induced_angle.py), with the posts in phase;
- the variances: a quarter car written out by hand (two masses, spring, damper, tyre,
  and the aero spring between body and post) integrated by ``scipy.integrate.quad``;
  and the closed form of a mass on a spring and damper driven by a white road
  velocity (ISO 8608 with ``w = 2``): ``var(x - z) = pi^2 G_d(n0) n0^2 V m / c``, from
  the standard integral ``int |b1 s / (a2 s^2 + a1 s + a0)|^2 dw = pi b1^2 / (a1 a2)``
  (e.g. Newland, *An Introduction to Random Vibrations*, 3rd ed., Appendix 1), which
  does not depend on the stiffness: an aero spring then leaves the variance unchanged.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from aeroride_cli.model import aero, halfcar, rig
from aeroride_cli.model.car import AeroMap, Poly2
from aeroride_cli.model.linearise import linearize
from aeroride_cli.model.road import N0
from aeroride_cli.model.trim import find_operating_point
from tests.cars import f3_like
from tests.model.helpers import decoupled_car, quarter_axle, trim_state

SPEEDS = np.array([30.0, 100.0, 160.0, 220.0]) / 3.6
H = 1e-6   # [m] or [m/s] central-difference step


@pytest.fixture(scope="module", params=["road", "inertial"])
def setup(request):
    car = f3_like(request.param)
    trim = find_operating_point(car, SPEEDS)
    assert np.all(trim.valid)
    return car, trim, rig.aero_springs(car, trim)


def test_stiffness_and_preload_equal_central_differences_of_the_axle_load_map(setup) -> None:
    """``K[i, j]`` = d(axle load i)/d(ride height j) of ``aero.axle_loads`` by central
    differences (step 1 um) at the trim heights, 1e-7 relative; preload = the map's
    loads at the trim, whose sum is the trim downforce."""
    car, trim, springs = setup
    for i, v in enumerate(trim.speed):
        hf, hr = trim.ride_height_front[i], trim.ride_height_rear[i]
        num = np.empty((2, 2))
        for j, (dhf, dhr) in enumerate(((H, 0.0), (0.0, H))):
            up = np.array(aero.axle_loads(car.aero, v, hf + dhf, hr + dhr))
            dn = np.array(aero.axle_loads(car.aero, v, hf - dhf, hr - dhr))
            num[:, j] = (up - dn) / (2 * H)
        assert np.allclose(springs.stiffness[i], num, rtol=1e-7,
                           atol=1e-7 * np.abs(num).max())
        loads = np.array(aero.axle_loads(car.aero, v, hf, hr))
        assert np.allclose(springs.preload[i], loads, rtol=1e-12)
        assert springs.preload[i].sum() == pytest.approx(trim.downforce[i], rel=1e-12)


def test_damping_equals_central_differences_of_the_induced_angle(setup) -> None:
    """``Cd[i, j]`` = d(axle load i)/d(upward body velocity at axle j) of the nonlinear
    ``halfcar.aero_loads`` (induced angle) by central differences of the state's
    velocities: the body moving up at the front axle only is ``z_s' = b/L``,
    ``theta' = 1/L``; at the rear only ``z_s' = a/L``, ``theta' = -1/L``."""
    car, trim, springs = setup
    a, b, L = car.a, car.b, car.wheelbase
    unit = {0: np.array([b / L, 1 / L]), 1: np.array([a / L, -1 / L])}
    for i, v in enumerate(trim.speed):
        x0 = trim_state(trim, i)
        num = np.empty((2, 2))
        for j in (0, 1):
            dx = np.zeros(8)
            dx[4:6] = unit[j] * H
            up = np.array(halfcar.aero_loads(car, x0 + dx, 0.0, 0.0, v)[:2])
            dn = np.array(halfcar.aero_loads(car, x0 - dx, 0.0, 0.0, v)[:2])
            num[:, j] = (up - dn) / (2 * H)
        assert np.allclose(springs.damping[i], num, rtol=1e-7,
                           atol=1e-7 * np.abs(num).max())
        # Downforce from the rear of the map only: both columns share its row ratio.
        assert np.linalg.matrix_rank(springs.damping[i], tol=1e-9 * np.abs(num).max()) == 1


def test_rig_with_full_aero_springs_is_the_track_model_with_posts_in_phase(setup) -> None:
    """Springs ``K`` between body and posts plus dampers ``Cd`` on the body velocity
    reproduce the track linearisation: the same ``A``, and ``B_f + B_r`` as the heave
    input (1e-12 of the largest entry)."""
    car, trim, springs = setup
    track = linearize(car, trim)
    m = rig.rig_model(car, trim, track, springs.stiffness, springs.damping)
    scale = np.abs(track.A).max()
    assert np.max(np.abs(m.A - track.A)) < 1e-12 * scale
    assert np.max(np.abs(m.B[..., 0] - track.B[..., 0] - track.B[..., 1])) < 1e-12 * scale
    assert np.all(m.B[..., 1] == 0.0)
    assert np.allclose(m.D[..., 0], track.D[..., 0] + track.D[..., 1], rtol=0, atol=0)


def test_classic_rig_has_no_aero_in_its_dynamics(setup) -> None:
    """Aero held at the preload: the rig's A equals central differences of the nonlinear
    equations of the same car with its aero maps zeroed, at the trim state (the
    suspension and tyres at the trim travel), 1e-6 relative."""
    car, trim, _ = setup
    from dataclasses import replace

    bare = replace(car, aero=replace(car.aero, cz=Poly2(), cm=Poly2(), ab=None))
    m = rig.rig_model(car, trim, linearize(car, trim), None, None)
    for i, v in enumerate(trim.speed):
        x0 = trim_state(trim, i)
        num = np.column_stack([(halfcar.state_derivative(bare, x0 + e, 0.0, 0.0, v)
                                - halfcar.state_derivative(bare, x0 - e, 0.0, 0.0, v))
                               / (2 * H) for e in np.eye(8) * H])
        assert np.allclose(m.A[i], num, rtol=1e-6, atol=1e-6 * np.abs(num).max())


def test_coupling_fraction_definition() -> None:
    """``||M - diag M||_F / ||M||_F`` on matrices worked by hand."""
    m = np.array([[[2.0, 0.0], [0.0, -3.0]], [[0.0, 1.0], [1.0, 0.0]],
                  [[1.0, 1.0], [1.0, 1.0]], [[0.0, 0.0], [0.0, 0.0]]])
    out = rig.coupling_fraction(m)
    assert out[:3] == pytest.approx([0.0, 1.0, np.sqrt(0.5)], rel=1e-15)
    assert np.isnan(out[3])


def front_map_car(k_t: float, m_u: float, reference: str = "road"):
    """Decoupled car (``I_y = m_s a b``) whose pitch moment depends on ``h_f`` only.

    ``C_m = -0.5 - 20 h_f`` [h_f in m]: the front load falls with front ride height
    (K_ff = -20 q S, a negative spring) and the rear load rises (K_rf = 20 q S); no rear
    height term, so no aero damping, and the front end never feels the rear.
    """
    axle = quarter_axle(m_u=m_u, k_s=60e3, c_s=3000.0, k_t=k_t)
    amap = AeroMap(reference_area=1.0, cz=Poly2(c0=1.0), cm=Poly2(c0=-0.5, hf=-20.0),
                   ride_height_reference=reference)  # type: ignore[arg-type]
    return decoupled_car(600.0, 2.8, 1.2, axle, axle, aero=amap)


@pytest.mark.parametrize("speed_kmh", [80.0, 160.0])
def test_quarter_car_by_hand_and_quadrature(speed_kmh: float) -> None:
    """Front quarter car written out by hand, integrated by scipy quad.

    Body ``m_f = m_s b / L`` on spring 60 kN/m and damper 3 kN s/m, wheel 35 kg on a
    250 kN/m tyre; on the rig with aero the aero spring ``K_ff`` acts between body
    and post, on the classic rig it is absent. Pitch moment ``q S L (-20) (x - z)``.
    Variance over 0.1-60 Hz of the ISO 8608 road, 1e-6 relative, for the rig, the
    per-axle rig (the same here: no coupling reaches the front), the classic rig, and
    the track (the front end does not see the rear road: equal to the rig).
    """
    car = front_map_car(k_t=250e3, m_u=35.0)
    v = speed_kmh / 3.6
    res = rig.rig_equivalence(car, np.array([v]), band=(0.1, 60.0))
    springs = res.springs
    qs = aero.dynamic_pressure(v, car.aero.air_density) * car.aero.reference_area
    assert springs.stiffness[0, 0, 0] == pytest.approx(-20.0 * qs, rel=1e-12)
    assert np.all(springs.damping == 0.0)
    m = car.sprung_mass * car.b / car.wheelbase
    k, c, mu, kt = 60e3, 3000.0, 35.0, 250e3
    g = qs * car.wheelbase * -20.0

    def variance(k_aero: float) -> float:
        def integrand(f: float) -> float:
            s = 2j * np.pi * f
            lhs = np.array([[m * s * s + c * s + k + k_aero, -(c * s + k)],
                            [-(c * s + k), mu * s * s + c * s + k + kt]])
            x, _ = np.linalg.solve(lhs, np.array([k_aero, kt], dtype=complex))
            return abs(g * (x - 1.0)) ** 2 * N0 ** 2 * v / f ** 2   # per unit G_d(n0)
        peaks = [np.sqrt((k + k_aero) / m) / (2 * np.pi), np.sqrt((k + kt) / mu) / (2 * np.pi)]
        val, err = quad(integrand, 0.1, 60.0, points=peaks, limit=400, epsabs=0,
                        epsrel=1e-10)
        return val

    with_aero = variance(springs.stiffness[0, 0, 0])
    without = variance(0.0)
    assert res.variance_of("rig")[0] == pytest.approx(with_aero, rel=1e-6)
    assert res.variance_of("rig_per_axle")[0] == pytest.approx(with_aero, rel=1e-6)
    assert res.variance_of("track")[0] == pytest.approx(with_aero, rel=1e-6)
    assert res.variance_of("rig_constant_aero")[0] == pytest.approx(without, rel=1e-6)
    assert abs(with_aero / without - 1) > 1e-3     # the aero spring matters on this band


def test_white_velocity_closed_form_mass_over_damper() -> None:
    """Rigid tyre (1e9 N/m, 0.1 kg wheel), 0.01-1000 Hz, 150 km/h, ``road`` reference:
    every arrangement gives ``var(M) = g^2 pi^2 G_d(n0) n0^2 V m_f / c`` within 0.5 %
    (the band misses about 1e-3 of it), whatever the aero spring (the closed form has no
    stiffness), and the track equals the rig to 1e-6."""
    car = front_map_car(k_t=1e9, m_u=0.1)
    v = 150 / 3.6
    res = rig.rig_equivalence(car, np.array([v]), band=(0.01, 1000.0))
    qs = aero.dynamic_pressure(v, car.aero.air_density) * car.aero.reference_area
    g = qs * car.wheelbase * -20.0
    m = car.sprung_mass * car.b / car.wheelbase
    closed = g * g * np.pi ** 2 * N0 ** 2 * v * m / 3000.0
    for name in rig.ARRANGEMENTS:
        assert res.variance_of(name)[0] == pytest.approx(closed, rel=5e-3), name
    assert res.variance_of("track")[0] == pytest.approx(res.variance_of("rig")[0], rel=1e-6)
