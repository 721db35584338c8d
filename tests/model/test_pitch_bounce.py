"""Undamped pitch and bounce frequencies of the sprung mass on stiff tyres.

Reference: Gillespie T.D., *Fundamentals of Vehicle Dynamics*, SAE, 1992, ch. 5
("Pitch/bounce" of the two-axle car). With ride rates ``k_f``, ``k_r`` (suspension in
series with tyre), ``alpha = (k_f + k_r)/m``, ``beta = (k_r b - k_f a)/m``,
``gamma = (k_f a^2 + k_r b^2)/(m r^2)``, ``r^2 = I/m``:

    w^2 = (alpha + gamma)/2 -/+ sqrt((alpha - gamma)^2/4 + beta^2/r^2)
"""

from __future__ import annotations

import numpy as np
import pytest

from aeroride_cli.model.car import Axle, Car
from aeroride_cli.model.linearise import linearize
from aeroride_cli.model.modes import MODE_NAMES, modal_analysis
from aeroride_cli.model.trim import find_operating_point
from tests.model.helpers import no_aero

K_TYRE = 1e10  # [N/m] a "very stiff" tyre: hop modes near 3 kHz


def gillespie_pitch_bounce(m: float, inertia: float, a: float, b: float, k_f: float,
                           k_r: float) -> np.ndarray:
    """Gillespie (1992) ch. 5 pitch/bounce natural frequencies, sorted. [Hz]"""
    r2 = inertia / m
    alpha = (k_f + k_r) / m
    beta = (k_r * b - k_f * a) / m
    gamma = (k_f * a**2 + k_r * b**2) / (m * r2)
    root = np.sqrt((alpha - gamma) ** 2 / 4 + beta**2 / r2)
    w2 = np.array([(alpha + gamma) / 2 - root, (alpha + gamma) / 2 + root])
    return np.sqrt(w2) / (2 * np.pi)


@pytest.mark.parametrize(("mass", "inertia", "wheelbase", "a", "k_f", "mr_f", "k_r", "mr_r"), [
    (500.0, 560.0, 2.8, 1.62, 140e3, 1.0, 160e3, 1.0),     # F3-like, rear-biased CG
    (1400.0, 2100.0, 2.7, 1.10, 30e3, 1.25, 24e3, 1.1),    # road car, front-heavy, MR != 1
    (700.0, 900.0, 3.0, 1.50, 90e3, 0.9, 90e3, 0.9),       # symmetric, pure pitch/bounce
])
def test_gillespie_1992_pitch_bounce_frequencies_stiff_tyre(
        mass: float, inertia: float, wheelbase: float, a: float, k_f: float, mr_f: float,
        k_r: float, mr_r: float) -> None:
    """Gillespie (1992) ch. 5 pitch/bounce frequencies against the half car's sprung modes.

    Aero off, zero damping, tyres 1e10 N/m, two corners per axle with motion ratio
    ``MR`` (wheel rate ``2 K / MR^2``, docs/model.md). The two sprung modes
    (front_end_bounce, rear_end_bounce, as a set) must match within 1e-4 relative: the
    unsprung masses on 1e10 N/m tyres move the sprung frequencies by ~1e-6.
    """
    front = Axle(unsprung_mass=30.0, tyre_rate=K_TYRE, spring_rate=k_f, motion_ratio=mr_f,
                 damping=0.0)
    rear = Axle(unsprung_mass=35.0, tyre_rate=K_TYRE, spring_rate=k_r, motion_ratio=mr_r,
                damping=0.0)
    car = Car(sprung_mass=mass, pitch_inertia=inertia, wheelbase=wheelbase,
              cg_to_front_axle=a, ride_height_front=0.03, ride_height_rear=0.04,
              front=front, rear=rear, aero=no_aero())
    model = linearize(car, find_operating_point(car, [20.0]))
    modes = modal_analysis(model, car.a, car.b)

    def ride_rate(k: float, mr: float) -> float:
        k_w = 2 * k / mr**2
        return k_w * K_TYRE / (k_w + K_TYRE)

    ref = gillespie_pitch_bounce(mass, inertia, a, wheelbase - a, ride_rate(k_f, mr_f),
                                 ride_rate(k_r, mr_r))
    cols = [MODE_NAMES.index("front_end_bounce"), MODE_NAMES.index("rear_end_bounce")]
    got = np.sort(modes.frequency[0, cols])
    np.testing.assert_allclose(got, ref, rtol=1e-4)
    np.testing.assert_allclose(modes.damping_ratio[0, cols], 0.0, atol=1e-9)
