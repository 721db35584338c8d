"""Shared builders for the physics tests: SI cars, trim states, direct transfer functions.

Nothing here computes a reference result; the references live in the tests.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from aeroride_cli.model.car import AeroMap, Axle, Car, Poly2
from aeroride_cli.model.linearise import LinearModel
from aeroride_cli.model.trim import TrimResult


def no_aero() -> AeroMap:
    """Aero switched off: all-zero ``C_z`` and ``C_m`` maps."""
    return AeroMap(reference_area=1.0, cz=Poly2(), cm=Poly2())


def quarter_axle(m_u: float, k_s: float, c_s: float, k_t: float) -> Axle:
    """An axle that is one quarter car: one corner, motion ratio 1, no bump stop."""
    return Axle(unsprung_mass=m_u, tyre_rate=k_t, spring_rate=k_s, motion_ratio=1.0,
                damping=c_s, bump_gap=0.0, bump_coefficients=(0.0, 0.0, 0.0, 0.0), corners=1)


def decoupled_car(sprung_mass: float, wheelbase: float, a: float, front: Axle, rear: Axle,
                  aero: AeroMap | None = None) -> Car:
    """Half car with ``I_y = m_s a b`` (dynamic index 1): front and rear decouple."""
    b = wheelbase - a
    return Car(sprung_mass=sprung_mass, pitch_inertia=sprung_mass * a * b, wheelbase=wheelbase,
               cg_to_front_axle=a, ride_height_front=0.03, ride_height_rear=0.04,
               front=front, rear=rear, aero=no_aero() if aero is None else aero,
               name="decoupled")


def trim_state(trim: TrimResult, i: int) -> np.ndarray:
    """State vector ``[z_s, theta, z_uf, z_ur, 0, 0, 0, 0]`` of trim ``i``.

    The unsprung masses sit a tyre deflection below the static position.
    """
    return np.array([trim.heave[i], trim.pitch[i], -trim.tyre_deflection_front[i],
                     -trim.tyre_deflection_rear[i], 0.0, 0.0, 0.0, 0.0])


def custom_outputs(model: LinearModel, C: np.ndarray, D: np.ndarray,
                   names: tuple[str, ...]) -> LinearModel:
    """The same dynamics with other output rows ``C`` (p, 8) and ``D`` (p, 2)."""
    n = model.speed.size
    return LinearModel(model.speed, model.A, model.B,
                       np.broadcast_to(C, (n,) + C.shape).copy(),
                       np.broadcast_to(D, (n,) + D.shape).copy(), names, model.wheelbase)


def direct_response(model: LinearModel, i: int, f: float) -> np.ndarray:
    """``H(j 2 pi f)`` of every output at speed ``i`` by a direct dense solve.

    ``C (jw I - A)^-1 (B_f + B_r e^(-jw tau)) + D_f + D_r e^(-jw tau)`` with numpy's
    solver, independent of the pole-residue evaluation in :mod:`response`.
    """
    w = 2 * np.pi * f
    e = np.exp(-1j * w * model.wheelbase / model.speed[i])
    b = model.B[i, :, 0] + model.B[i, :, 1] * e
    x = np.linalg.solve(1j * w * np.eye(8) - model.A[i], b)
    return model.C[i] @ x + model.D[i, :, 0] + model.D[i, :, 1] * e


def assert_same_trim(a: TrimResult, b: TrimResult) -> None:
    """Every field of two trims equal, bit for bit (NaN equal to NaN), dtypes too."""
    for f in dataclasses.fields(TrimResult):
        x, y = getattr(a, f.name), getattr(b, f.name)
        assert x.dtype == y.dtype, f.name
        assert np.array_equal(x, y, equal_nan=True), f.name
