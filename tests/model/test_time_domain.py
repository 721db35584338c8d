"""The linear frequency response against time integration of the nonlinear model.

Reference: the nonlinear equations of motion (docs/model.md) integrated in time
by scipy's ``solve_ivp`` under a small sinusoidal road with the exact wheelbase delay
(paper eqs. 5-6). For a small amplitude the steady-state harmonic of the aero pitch
moment must equal ``|H|`` of the linearisation about the trim (paper section 4).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from aeroride_cli.model import halfcar
from aeroride_cli.model.linearise import linearize
from aeroride_cli.model.response import frequency_response
from aeroride_cli.model.trim import find_operating_point
from tests.cars import f3_like
from tests.model.helpers import trim_state

AMPLITUDE = 1e-4    # [m] road amplitude, 0.1 mm
SPEED = 150 / 3.6   # [m/s]
SETTLE = 2.5        # [s] integrated before the fit window
WINDOW = 1.0        # [s] fit window: 2, 6 and 15 whole periods


@pytest.fixture(scope="module")
def setup():
    car = f3_like(damping=8000.0)
    trim = find_operating_point(car, [SPEED])
    assert trim.valid[0]
    # The 0.1 mm excitation stays clear of the rear bump-stop kink (gap 6 mm).
    assert abs(trim.travel_rear[0] - car.rear.bump_gap) > 5e-4
    model = linearize(car, trim)
    return car, trim, model


@pytest.mark.parametrize("frequency", [2.0, 6.0, 15.0])
def test_nonlinear_time_integration_harmonic_equals_frequency_response(setup, frequency: float
                                                                       ) -> None:
    """solve_ivp (LSODA, rtol 1e-9) of the nonlinear half car vs ``|H|`` of pitch moment.

    f3_like(damping=8000) at 150 km/h, aero on, road reference. Front road
    ``A sin(wt)``, rear ``A sin(w(t - L/V))``, A = 0.1 mm, from the trim state. Every
    eigenvalue decays faster than 3/s, so after 2.5 s the transient is < 1e-3 of its
    start; the steady-state amplitude of ``M_a - M_a,trim`` is fitted by least squares
    on sin, cos and a constant over the last 1 s. Amplitude and phase must agree within
    1 % of ``|H|`` (observed ~2e-4: the quadratic terms of maps and bump stop at 0.1 mm).
    """
    car, trim, model = setup
    # Decay checked on the eigenvalues themselves (independent of modal_analysis).
    lam = np.linalg.eigvals(model.A[0])
    assert np.all(-lam.real > 3.0)
    assert np.all(-lam.real / np.abs(lam) > 0.09)
    w = 2 * np.pi * frequency
    tau = car.wheelbase / SPEED

    def road(t: float) -> tuple[float, float]:
        return AMPLITUDE * np.sin(w * t), AMPLITUDE * np.sin(w * (t - tau))

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        return halfcar.state_derivative(car, x, *road(t), SPEED)

    x0 = trim_state(trim, 0)
    t_end = SETTLE + WINDOW
    sol = solve_ivp(rhs, (0.0, t_end), x0, method="LSODA", rtol=1e-9, atol=1e-13,
                    dense_output=True)
    assert sol.success
    t = np.linspace(SETTLE, t_end, 301)
    xs = sol.sol(t)
    y0 = halfcar.outputs(car, x0, 0.0, 0.0, SPEED)[0]
    y = np.array([halfcar.outputs(car, xs[:, k], *road(tk), SPEED)[0]
                  for k, tk in enumerate(t)]) - y0
    basis = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
    amplitude = np.hypot(coef[0], coef[1]) / AMPLITUDE
    h = frequency_response(model, [frequency])[0, 0, model.output_index("pitch_moment")]
    assert amplitude == pytest.approx(abs(h), rel=1e-2)
    # Phase too: the input is Im(A e^(jwt)), so y = Im(H A e^(jwt)) = A (Re H sin + Im H cos).
    assert coef[0] / AMPLITUDE == pytest.approx(h.real, abs=1e-2 * abs(h))
    assert coef[1] / AMPLITUDE == pytest.approx(h.imag, abs=1e-2 * abs(h))
