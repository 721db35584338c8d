"""The analytic linearisation against numerical differentiation of the nonlinear model.

Reference: the definition of the Jacobian, evaluated by second-order central
differences of the nonlinear equations of motion and outputs (docs/model.md
and 5; paper section 3.2, eqs. 29-30) - no use of the analytic derivatives.
"""

from __future__ import annotations

import numpy as np
import pytest

from aeroride_cli.model import halfcar
from aeroride_cli.model.linearise import OUTPUTS, linearize
from aeroride_cli.model.trim import find_operating_point
from tests.cars import f3_like
from tests.model.helpers import trim_state

SPEEDS_KMH = np.array([60.0, 120.0, 170.0, 230.0])
STEP = 1e-6  # [m, rad, m/s, rad/s] central-difference step


def central_jacobian(fun, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """d fun / d x and d fun / d u by central differences (step STEP)."""
    jx = np.column_stack([(fun(x + e, u) - fun(x - e, u)) / (2 * STEP)
                          for e in np.eye(x.size) * STEP])
    ju = np.column_stack([(fun(x, u + e) - fun(x, u - e)) / (2 * STEP)
                          for e in np.eye(u.size) * STEP])
    return jx, ju


def assert_rows_close(num: np.ndarray, ana: np.ndarray, rtol: float, what: str) -> None:
    """Element-wise ``rtol`` with an absolute floor of ``rtol`` x the row's largest entry."""
    scale = np.max(np.abs(ana), axis=1, keepdims=True)
    scale = np.where(scale > 0, scale, 1.0)
    assert np.all(np.abs(num - ana) <= rtol * (np.abs(ana) + scale)), (
        what, np.max(np.abs(num - ana) / (np.abs(ana) + scale)))


@pytest.mark.parametrize("reference", ["road", "inertial"])
def test_paper_eq29_30_linearisation_equals_central_difference_jacobian(reference: str) -> None:
    """Paper eqs. 29-30 / docs/model.md: A, B, C, D are the exact Jacobians.

    tests.cars.f3_like() with aero on, ride heights from the ``road`` and the
    ``inertial`` reference, at 60-230 km/h (every trim travel is more than 20 FD steps
    from a bump-stop gap, so the differences never straddle a kink). A and B from
    ``halfcar.state_derivative``, C and D from ``halfcar.outputs``; 1e-6 relative.
    """
    car = f3_like(reference)
    speeds = SPEEDS_KMH / 3.6
    trim = find_operating_point(car, speeds)
    assert np.all(trim.valid)
    for axle, travel in ((car.front, trim.travel_front), (car.rear, trim.travel_rear)):
        assert np.all(np.abs(travel / axle.motion_ratio - axle.bump_gap) > 20 * STEP)
    model = linearize(car, trim)
    assert model.outputs == OUTPUTS
    for i, v in enumerate(speeds):
        x0 = trim_state(trim, i)
        u0 = np.zeros(2)
        # The trim is an equilibrium, so the deviation model has no offset.
        assert np.max(np.abs(halfcar.state_derivative(car, x0, 0.0, 0.0, v))) < 1e-8

        def f(x: np.ndarray, u: np.ndarray, v: float = v) -> np.ndarray:
            return halfcar.state_derivative(car, x, u[0], u[1], v)

        def g(x: np.ndarray, u: np.ndarray, v: float = v) -> np.ndarray:
            return halfcar.outputs(car, x, u[0], u[1], v)

        num_a, num_b = central_jacobian(f, x0, u0)
        num_c, num_d = central_jacobian(g, x0, u0)
        assert_rows_close(np.hstack([num_a, num_b]), np.hstack([model.A[i], model.B[i]]),
                          1e-6, f"A|B at {v * 3.6:.0f} km/h")
        assert_rows_close(np.hstack([num_c, num_d]), np.hstack([model.C[i], model.D[i]]),
                          1e-6, f"C|D at {v * 3.6:.0f} km/h")
        # The trim outputs are the trim's own values.
        y0 = g(x0, u0)
        assert y0[OUTPUTS.index("pitch_moment")] == pytest.approx(trim.pitch_moment[i],
                                                                  rel=1e-12)
        assert y0[OUTPUTS.index("ride_height_rear")] == pytest.approx(
            trim.ride_height_rear[i], rel=1e-12)
