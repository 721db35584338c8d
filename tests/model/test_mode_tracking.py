"""Modes followed across speed by shape continuity.

Reference: the non-crossing rule for a symmetric two-parameter eigenproblem (von
Neumann-Wigner; mode veering in structural dynamics, Perkins & Mote 1986): two coupled
modes whose uncoupled frequencies cross do not cross themselves, their shapes trade
places instead. A mode followed continuously is therefore always the lower (or always
the higher) of the two branches, which numpy's sorted eigenvalues give without our
code. The half car is built by hand (mass and stiffness matrices), not linearised by
the library.
"""

from __future__ import annotations

import numpy as np

from aeroride_cli.model.linearise import LinearModel
from aeroride_cli.model.modes import Modes, modal_analysis, modal_assurance, track_modes

A_CG, B_CG = 1.5, 1.5            # CG to axles [m]
MASS, MU = 700.0, 40.0           # body and wheel masses [kg]
INERTIA = 0.9 * MASS * A_CG * B_CG   # dynamic index 0.9: weakly coupled ends [kg m^2]
K_F, K_R, K_T = 80e3, 120e3, 300e3   # springs [N/m]
C_S = 1.5e3                      # suspension dampers [N s/m]


def half_car(speed: np.ndarray) -> LinearModel:
    """State matrices of a half car whose front end stiffens with speed (an aero
    stiffness ``k_a = 2 V^2`` N/m at the front body point), so that the front-end
    bounce frequency starts below the rear one and ends above it."""
    n = speed.size
    M = np.diag([MASS, INERTIA, MU, MU])
    # Coordinates: z_s, theta, z_uf, z_ur; body points z_s + a theta, z_s - b theta.
    Tf = np.array([1.0, A_CG, -1.0, 0.0])
    Tr = np.array([1.0, -B_CG, 0.0, -1.0])
    Pf = np.array([1.0, A_CG, 0.0, 0.0])
    A = np.zeros((n, 8, 8))
    for i, v in enumerate(speed):
        K = (K_F * np.outer(Tf, Tf) + K_R * np.outer(Tr, Tr)
             + 2.0 * v ** 2 * np.outer(Pf, Pf) + np.diag([0, 0, K_T, K_T]))
        C = C_S * (np.outer(Tf, Tf) + np.outer(Tr, Tr))
        Mi = np.linalg.inv(M)
        A[i, :4, 4:] = np.eye(4)
        A[i, 4:, :4] = -Mi @ K
        A[i, 4:, 4:] = -Mi @ C
    return LinearModel(speed=speed, A=A, B=np.zeros((n, 8, 2)), C=np.zeros((n, 0, 8)),
                       D=np.zeros((n, 0, 2)), outputs=(), wheelbase=A_CG + B_CG)


SPEEDS = np.linspace(0.0, 320.0, 241)     # [m/s]; k_a rises to 205 kN/m


def sprung_branches(model: LinearModel) -> np.ndarray:
    """The two lowest natural frequencies (the body modes), sorted, per speed. [Hz]"""
    out = []
    for A in model.A:
        lam = np.linalg.eigvals(A)
        up = lam[lam.imag > 0]
        out.append(np.sort(np.abs(up))[:2] / (2 * np.pi))
    return np.array(out)


def test_shape_rule_swaps_the_body_modes_in_this_case() -> None:
    """Guard: the case is one where naming by shape at each speed changes names."""
    modes = modal_analysis(half_car(SPEEDS), A_CG, B_CG)
    low = sprung_branches(half_car(SPEEDS))[:, 0]
    on_low = np.isclose(modes.frequency[:, 0], low, rtol=1e-9)
    assert on_low[0] and not on_low[-1]


def test_tracked_modes_follow_one_branch_and_keep_lowest_speed_names() -> None:
    model = half_car(SPEEDS)
    by_shape = modal_analysis(model, A_CG, B_CG)
    tracked = track_modes(by_shape)
    branches = sprung_branches(model)
    # Names at the lowest speed are the shape rule's.
    np.testing.assert_array_equal(tracked.frequency[0], by_shape.frequency[0])
    # Front-end bounce starts on the lower branch (soft front) and stays on it.
    np.testing.assert_allclose(tracked.frequency[:, 0], branches[:, 0], rtol=1e-9)
    np.testing.assert_allclose(tracked.frequency[:, 1], branches[:, 1], rtol=1e-9)
    # Consecutive shapes of every tracked mode are alike (MAC close to 1).
    assert tracked.shape is not None
    for i in range(1, SPEEDS.size):
        mac = np.diag(modal_assurance(tracked.shape[i - 1], tracked.shape[i]))
        assert np.all(mac > 0.8), (SPEEDS[i], mac)
    # Every speed still has each mode once: the same frequencies, reordered.
    np.testing.assert_allclose(np.sort(tracked.frequency, axis=1),
                               np.sort(by_shape.frequency, axis=1))


def _join(parts: list[Modes]) -> Modes:
    return Modes(*(np.concatenate([getattr(p, f) for p in parts])
                   for f in ("speed", "eigenvalues", "frequency", "damping_ratio",
                             "unstable", "pole", "shape")))


def test_tracking_over_joined_chunks_equals_tracking_the_whole_grid() -> None:
    """The sweep evaluates speeds in chunks; per-speed naming does not depend on the
    chunk, so tracking the joined chunks gives the whole-grid result."""
    model = half_car(SPEEDS)
    whole = track_modes(modal_analysis(model, A_CG, B_CG))
    parts = []
    for lo in range(0, SPEEDS.size, 48):
        sl = slice(lo, lo + 48)
        part = LinearModel(speed=model.speed[sl], A=model.A[sl], B=model.B[sl],
                           C=model.C[sl], D=model.D[sl], outputs=(), wheelbase=3.0)
        parts.append(modal_analysis(part, A_CG, B_CG))
    joined = track_modes(_join(parts))
    np.testing.assert_array_equal(joined.frequency, whole.frequency)
    np.testing.assert_array_equal(joined.damping_ratio, whole.damping_ratio)


def test_speeds_without_modes_are_skipped() -> None:
    model = half_car(SPEEDS)
    A = model.A.copy()
    A[100:103] = np.nan                    # three speeds without a trim
    broken = LinearModel(speed=model.speed, A=A, B=model.B, C=model.C, D=model.D,
                         outputs=(), wheelbase=3.0)
    tracked = track_modes(modal_analysis(broken, A_CG, B_CG))
    assert np.all(np.isnan(tracked.frequency[100:103]))
    ok = np.ones(SPEEDS.size, bool)
    ok[100:103] = False
    np.testing.assert_allclose(tracked.frequency[ok, 0], sprung_branches(model)[ok, 0],
                               rtol=1e-9)
