"""The induced angle of attack taken relative to the ground (``road`` reference).

The aero map is evaluated at ``h_f`` and ``h_r,eff = h_r + (L/V)(z_s' - L theta')
- (z_rf - z_rr)``: paper eq. 21 (induced angle from the heave and pitch velocities),
with the heave-induced angle measured from the mean ground slope over the wheelbase,
``(z_rf - z_rr) / L``, when ride heights are measured from the road.

References used here, none of them the analytic linearisation itself:
- the definition of the Jacobian, by central differences of the nonlinear equations
  (``halfcar.state_derivative``, ``halfcar.outputs``);
- the exact steady state of a car climbing a constant slope (rigid translation of the
  trim: every point rises at ``V * slope``, the body pitches by the slope), checked on
  the nonlinear equations and by time integration with ``solve_ivp``;
- the small-frequency expansion of a delayed linear system,
  ``H(s) = H(0) + s H'(0) + O(s^2)`` with ``H(0) = -C A^-1 (B_f + B_r) + D_f + D_r`` and
  ``H'(0) = -C A^-2 (B_f + B_r) + tau C A^-1 B_r - tau D_r``: on a ramp road the
  steady-state output is ``H(0) z + H'(0) dz/dt``, so a car that sees no induced angle
  on a long hill needs both to vanish;
- for ``inertial``: the paper-literal formula ``h_r + (L/V)(z_s' - L theta')`` written
  out by hand.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from aeroride_cli.model import aero, halfcar
from aeroride_cli.model.linearise import LinearModel, linearize
from aeroride_cli.model.trim import find_operating_point
from tests.cars import f3_like
from tests.model.helpers import direct_response, trim_state

SPEEDS_KMH = np.array([20.0, 60.0, 150.0, 230.0])
STEP = 1e-6
AERO = ("pitch_moment", "aerobalance", "cz")


def with_aero_loads(car, model: LinearModel) -> tuple[LinearModel, tuple[str, ...]]:
    """The model with the aero axle loads appended as outputs.

    ``F_ar = -M_a / L`` and ``F_af = q S C_z + M_a / L`` (docs/model.md axle
    split), linear combinations of the ``cz`` and ``pitch_moment`` rows.
    """
    qs = aero.dynamic_pressure(model.speed, car.aero.air_density) * car.aero.reference_area
    L = car.wheelbase
    im, iz = model.output_index("pitch_moment"), model.output_index("cz")
    rows_c = [qs[:, None] * model.C[:, iz] + model.C[:, im] / L, -model.C[:, im] / L]
    rows_d = [qs[:, None] * model.D[:, iz] + model.D[:, im] / L, -model.D[:, im] / L]
    C = np.concatenate([model.C, np.stack(rows_c, axis=1)], axis=1)
    D = np.concatenate([model.D, np.stack(rows_d, axis=1)], axis=1)
    names = (*model.outputs, "aero_load_front", "aero_load_rear")
    return LinearModel(model.speed, model.A, model.B, C, D, names, model.wheelbase), (
        *AERO, "aero_load_front", "aero_load_rear")


@pytest.fixture(scope="module", params=["road", "inertial"])
def setup(request):
    car = f3_like(request.param)
    speeds = SPEEDS_KMH / 3.6
    trim = find_operating_point(car, speeds)
    assert np.all(trim.valid)
    return car, trim, linearize(car, trim)


def test_central_difference_jacobian_of_road_inputs_and_state(setup) -> None:
    """Central differences (step 1e-6) of ``halfcar`` vs the analytic A, B, C, D.

    f3_like at 20-230 km/h, both references; 1e-6 relative with a row-scale floor.
    The road-input columns (B, D) carry the ground-slope term with ``road``; the state
    columns (A, C) do not depend on it.
    """
    car, trim, model = setup
    for i, v in enumerate(trim.speed):
        x0 = trim_state(trim, i)

        def fx(x, u, v=v):
            return np.concatenate([halfcar.state_derivative(car, x, u[0], u[1], v),
                                   halfcar.outputs(car, x, u[0], u[1], v)])

        u0 = np.zeros(2)
        num_x = np.column_stack([(fx(x0 + e, u0) - fx(x0 - e, u0)) / (2 * STEP)
                                 for e in np.eye(8) * STEP])
        num_u = np.column_stack([(fx(x0, u0 + e) - fx(x0, u0 - e)) / (2 * STEP)
                                 for e in np.eye(2) * STEP])
        ana_x = np.vstack([model.A[i], model.C[i]])
        ana_u = np.vstack([model.B[i], model.D[i]])
        for num, ana, what in ((num_x, ana_x, "A|C"), (num_u, ana_u, "B|D")):
            scale = np.max(np.abs(np.hstack([ana_x, ana_u])), axis=1, keepdims=True)
            scale = np.where(scale > 0, scale, 1.0)
            err = np.abs(num - ana) / (np.abs(ana) + scale)
            assert np.all(err < 1e-6), (what, v * 3.6, err.max())


def test_road_reference_map_heights_do_not_depend_on_rear_road(setup) -> None:
    """With ``road``, ``h_r,eff`` loses ``z_rr`` (``h_r`` and the slope term cancel):
    every aero output has a zero rear road column in D; with ``inertial`` both
    columns are zero (docs/model.md: the ground is flat)."""
    car, _, model = setup
    for name in AERO:
        d = model.D[:, model.output_index(name)]
        assert np.all(d[:, 1] == 0.0)
        if car.aero.ride_height_reference == "road":
            assert np.all(np.abs(d[:, 0]) > 0)
        else:
            assert np.all(d[:, 0] == 0.0)


def test_long_hill_nonlinear_steady_state_sees_trim_aero(setup) -> None:
    """Exact rigid translation on a 2 % slope: nonlinear accelerations zero and the aero
    loads equal the trim's, to rounding, with ``road`` (the ground-slope term cancels
    the heave-induced angle ``(L/V) V slope = L slope``). With ``inertial`` the ride
    heights themselves move with the hill, so the aero loads differ."""
    car, trim, _ = setup
    slope, L, a = 0.02, car.wheelbase, car.a
    for i, v in enumerate(trim.speed):
        x0 = trim_state(trim, i)
        # Front road 50 mm up the hill, rear one wheelbase back down the slope.
        z_rf, z_rr = 0.05, 0.05 - slope * L
        x = x0 + np.array([z_rf - a * slope, slope, z_rf, z_rr, v * slope, 0.0, v * slope,
                           v * slope])
        dx = halfcar.state_derivative(car, x, z_rf, z_rr, v)
        assert np.allclose(dx[:4], [v * slope, 0.0, v * slope, v * slope], atol=1e-12)
        f0 = halfcar.aero_loads(car, x0, 0.0, 0.0, v)
        f1 = halfcar.aero_loads(car, x, z_rf, z_rr, v)
        if car.aero.ride_height_reference == "road":
            assert np.max(np.abs(dx[4:])) < 1e-8 * car.sprung_mass
            assert np.allclose(f1, f0, rtol=1e-12, atol=1e-9)
        else:
            assert abs(f1[0] - f0[0]) > 1.0


def test_long_hill_time_integration_returns_to_trim_aero() -> None:
    """solve_ivp (LSODA, rtol 1e-9) of the nonlinear car from the trim on a flat road
    onto a 1 % ramp at 40 km/h, f3_like(damping=8000), ``road`` reference.

    Once the transient has decayed (6 s; every eigenvalue decays faster than 3/s) the
    aero axle loads (so the pitch moment too) are back at the trim values within 1e-4
    of the total load, and the body has climbed with the road (heave and pitch of the
    rigid translation). Without the ground term the induced angle would hold an offset
    of ``L slope = 28 mm`` of effective rear ride height, a large load change."""
    car = f3_like("road", damping=8000.0)
    v = 40 / 3.6
    trim = find_operating_point(car, [v])
    model = linearize(car, trim)
    assert np.all(-np.linalg.eigvals(model.A[0]).real > 3.0)
    slope, tau = 0.01, car.wheelbase / v

    def road(t: float) -> tuple[float, float]:
        return slope * v * max(t, 0.0), slope * v * max(t - tau, 0.0)

    def rhs(t, x):
        return halfcar.state_derivative(car, x, *road(t), v)

    x0 = trim_state(trim, 0)
    t_end = 6.0
    sol = solve_ivp(rhs, (0.0, t_end), x0, method="LSODA", rtol=1e-9, atol=1e-12,
                    max_step=0.01)
    assert sol.success
    f_trim = np.array(halfcar.aero_loads(car, x0, 0.0, 0.0, v))
    f_end = np.array(halfcar.aero_loads(car, sol.y[:, -1], *road(t_end), v))
    assert np.all(np.abs(f_end - f_trim)[:2] < 1e-4 * abs(f_trim[0] + f_trim[1]))
    # The car did climb: the body rose with the road.
    assert sol.y[0, -1] == pytest.approx(x0[0] + slope * (v * t_end - car.a), rel=1e-6)
    assert sol.y[1, -1] == pytest.approx(x0[1] + slope, rel=1e-6)


def test_long_hill_dc_gain_and_slope_of_every_aero_output_vanish(setup) -> None:
    """``H(0)`` and ``H'(0)`` (closed forms above) of pitch moment, aerobalance, C_z and
    both aero loads are zero with ``road`` (1e-9 of the 1 Hz gain, in seconds for H'),
    so the response falls like f^2: |H(1e-4 Hz)| < 1e-6 |H(1 Hz)| and a tenfold
    frequency step down divides it by 100 (+/- 2 %). With ``inertial`` the DC gain is
    not zero (a hill raises the body above an inertial floor)."""
    car, trim, model0 = setup
    model, names = with_aero_loads(car, model0)
    rows = [model.output_index(n) for n in names]
    for i, v in enumerate(trim.speed):
        A, C = model.A[i], model.C[i][rows]
        Bf, Br = model.B[i, :, 0], model.B[i, :, 1]
        Df, Dr = model.D[i][rows, 0], model.D[i][rows, 1]
        tau = car.wheelbase / v
        ainv_b = np.linalg.solve(A, Bf + Br)
        h0 = -C @ ainv_b + Df + Dr
        h1 = -C @ np.linalg.solve(A, ainv_b) + tau * C @ np.linalg.solve(A, Br) - tau * Dr
        h_1hz = np.abs(direct_response(model, i, 1.0)[rows])
        h_lo = np.abs(direct_response(model, i, 1e-4)[rows])
        h_lo10 = np.abs(direct_response(model, i, 1e-3)[rows])
        if car.aero.ride_height_reference == "road":
            assert np.all(np.abs(h0) < 1e-9 * h_1hz), (v * 3.6, h0 / h_1hz)
            assert np.all(np.abs(h1) < 1e-9 * h_1hz), (v * 3.6, h1 / h_1hz)
            assert np.all(h_lo < 1e-6 * h_1hz), (v * 3.6, h_lo / h_1hz)
            assert np.allclose(h_lo10 / h_lo, 100.0, rtol=0.02)
        else:
            assert np.all(np.abs(h0) > 1e-3 * h_1hz)


def test_inertial_reference_is_the_paper_formula_without_the_ground_term() -> None:
    """``inertial``: the map heights are exactly ``h_f0 + z_s + a theta`` and
    ``h_r0 + z_s - b theta + (L/V)(z_s' - L theta')``, whatever the road (paper eq. 21
    and 30, written out here); the aero loads from them equal ``halfcar``'s. Its A and C
    equal the ``road`` car's (the ground term enters B and D only)."""
    car = f3_like("inertial")
    rng = np.random.default_rng(3)
    L, a, b = car.wheelbase, car.a, car.b
    for _ in range(5):
        x = rng.normal(scale=[5e-3, 5e-3, 2e-3, 2e-3, 0.1, 0.1, 0.1, 0.1])
        z_rf, z_rr = rng.normal(scale=5e-3, size=2)
        v = rng.uniform(10.0, 70.0)
        hf = car.ride_height_front + x[0] + a * x[1]
        hr = car.ride_height_rear + x[0] - b * x[1]
        hr_eff = hr + (L / v) * (x[4] - L * x[5])
        assert np.allclose(halfcar.ride_heights(car, x, z_rf, z_rr, v), (hf, hr, hr_eff),
                           rtol=0, atol=1e-15)
        f_af, f_ar = aero.axle_loads(car.aero, v, hf, hr_eff)
        assert np.allclose(halfcar.aero_loads(car, x, z_rf, z_rr, v)[:2], (f_af, f_ar),
                           rtol=1e-13)
    speeds = SPEEDS_KMH / 3.6
    m_in = linearize(car, find_operating_point(car, speeds))
    road_car = f3_like("road")
    m_road = linearize(road_car, find_operating_point(road_car, speeds))
    assert np.allclose(m_in.A, m_road.A, rtol=1e-12, atol=0)
    assert np.allclose(m_in.C, m_road.C, rtol=1e-12, atol=0)
    # Only the tyres take the road with inertial.
    assert np.count_nonzero(m_in.B) == 2 * speeds.size
