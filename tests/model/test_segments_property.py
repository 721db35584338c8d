"""The frequency-segment march of the variance integral always ends, and tiles the band.

Properties (hypothesis) of :func:`aeroride_cli.model.response.integration_segments`
over poles with damping ratios from exactly 0 to 1 and natural frequencies across the
band and beyond its ends: the march returns, every speed's segments are ascending,
contiguous, start at ``f1`` and end at ``f2`` exactly, and their number stays under
the bound the march's geometry gives (each step doubles ``f``, ends the band, or moves
``f`` a factor 4 nearer to or further from a peak).

Accuracy at vanishing damping is checked against the closed form of the white-noise
response of a single oscillator (Crandall and Mark, *Random Vibration in Mechanical
Systems*, 1963, eq. 2.58 and its velocity analogue):
``integral_0^inf dw / ((w_n^2 - w^2)^2 + (2 zeta w_n w)^2) = pi / (4 zeta w_n^3)``.
"""

from __future__ import annotations

import math
import signal
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from aeroride_cli.model import response
from aeroride_cli.model.linearise import LinearModel
from aeroride_cli.model.response import ModalForm, integration_segments, variance_density

WHEELBASE = 2.8  # [m]
#: The root at 62.5 km/h of the bundled car with a 1 mm rear bump-stop gap and a
#: 184 N/mm rear spring (damping ratio -1.5e-8 of 1: the march once stalled on it). [1/s]
STALL_ROOT = -5.3973073466107024e-07 + 35.29560896741215j


@contextmanager
def time_limit(seconds: int = 10) -> Iterator[None]:
    """Fail (not hang) a call that does not return within ``seconds``."""
    def fail(signum: int, frame: object) -> None:
        raise TimeoutError(f"did not return within {seconds} s")

    old = signal.signal(signal.SIGALRM, fail)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def roots(zeta: float, fn: float) -> tuple[complex, complex]:
    """The two roots of ``s^2 + 2 zeta w_n s + w_n^2`` (``w_n = 2 pi fn``). [1/s]"""
    wn = 2 * np.pi * fn
    if zeta < 1:
        wd = wn * math.sqrt(1 - zeta * zeta)
        return complex(-zeta * wn, wd), complex(-zeta * wn, -wd)
    d = wn * math.sqrt(zeta * zeta - 1)
    return complex(-zeta * wn + d, 0.0), complex(-zeta * wn - d, 0.0)


def bare_form(poles: np.ndarray, speed: np.ndarray) -> ModalForm:
    """A pole-residue form with the given poles (n, 8) and zero residues (one output)."""
    n = speed.size
    model = LinearModel(speed, np.zeros((n, 8, 8)), np.zeros((n, 8, 2)), np.zeros((n, 1, 8)),
                        np.zeros((n, 1, 2)), ("y",), WHEELBASE)
    res = np.zeros((n, 1, 8), dtype=complex)
    return ModalForm(speed, poles.astype(complex), res, res.copy(), model.D,
                     np.zeros(n, dtype=bool), model)


def march_bound(poles: np.ndarray, band: tuple[float, float]) -> int:
    """Most segments of one speed: march steps, plus their wheelbase-delay splits."""
    f1, f2 = band
    up = poles[poles.imag > 0]
    fd = up.imag / (2 * np.pi)
    g = np.maximum(np.abs(up.real) / (2 * np.pi), response._G_FLOOR * np.maximum(fd, 1.0))
    steps = (math.log2(f2) - math.log2(f1) + 2
             + sum(2 * max(math.log(f2, 4) - math.log(gk, 4), 0.0) + 6 for gk in g))
    return int(2 * steps) + response._MAX_DELAY_SEGMENTS


def check_tiling(form: ModalForm, band: tuple[float, float]) -> None:
    f1, f2 = band
    with time_limit():
        sidx, lo, hi = integration_segments(form, band)
    assert np.all(np.diff(sidx) >= 0)                       # grouped by speed
    for i in range(form.speed.size):
        sel = sidx == i
        a, b = lo[sel], hi[sel]
        assert a.size > 0
        assert a[0] == f1 and b[-1] == f2                   # the band's ends, exactly
        assert np.all(b > a)                                # ascending, none empty
        assert np.array_equal(b[:-1], a[1:])                # contiguous: each f once
        assert a.size <= march_bound(form.poles[i], band)


zetas = st.one_of(st.just(0.0), st.just(1.0), st.floats(0.0, 1.0),
                  st.floats(-12, -5).map(lambda e: 10.0 ** e))
bands = st.tuples(st.floats(-3, 0.5), st.floats(0.3, 6)).map(
    lambda t: (10.0 ** t[0], min(10.0 ** (t[0] + t[1]), 1e3)))


@st.composite
def cases(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray, tuple[float, float]]:
    band = draw(bands)
    n = draw(st.integers(1, 3))
    lf1, lf2 = math.log10(band[0]), math.log10(band[1])
    poles = np.zeros((n, 8), dtype=complex)
    for i in range(n):
        for k in range(4):
            fn = 10.0 ** draw(st.floats(lf1 - 1, lf2 + 1))
            poles[i, 2 * k:2 * k + 2] = roots(draw(zetas), fn)
    speed = np.array(draw(st.lists(st.floats(0.5, 100.0), min_size=n, max_size=n)))
    return poles, speed, band


@settings(max_examples=300, deadline=2000, suppress_health_check=[HealthCheck.too_slow])
@given(cases())
@example((np.array([[STALL_ROOT, STALL_ROOT.conjugate(), -1.59 + 24.84j, -1.59 - 24.84j,
                     -110.8 + 126.7j, -110.8 - 126.7j, -323.8, -92.7]]),
          np.array([62.5 / 3.6]), (0.1, 60.0)))
@example((np.array([[35.3j, -35.3j, 1e-3j, -1e-3j, 6e3j, -6e3j, -0.0 + 1.0j, -1.0j]]),
          np.array([10.0]), (0.1, 60.0)))
def test_segments_terminate_and_tile_the_band(
        case: tuple[np.ndarray, np.ndarray, tuple[float, float]]) -> None:
    """Property: any poles (damping 0..1, frequencies in and beyond the band) give an
    exact, bounded tiling of the band (the march's own geometry is the reference)."""
    poles, speed, band = case
    check_tiling(bare_form(poles, speed), band)


@pytest.mark.parametrize("band", [(0.1, 60.0), (1e-3, 1e3), (0.1, 1e31), (1e-300, 1e300)])
def test_segments_tile_extreme_bands(band: tuple[float, float]) -> None:
    """Bands far beyond any physical use (the library accepts up to 1e300 Hz) still
    tile exactly and in a bounded number of segments."""
    poles = np.array([[STALL_ROOT, STALL_ROOT.conjugate(), 0.0 + 2.0j, 0.0 - 2.0j,
                       -1.0 + 1e29j, -1.0 - 1e29j, -5.0, -1e30]])
    check_tiling(bare_form(poles, np.array([17.4])), band)


def test_segments_refuse_a_band_outside_doubles() -> None:
    poles = np.array([[-1 + 10j, -1 - 10j, -1 + 20j, -1 - 20j, -1, -2, -3, -4]])
    for band in [(0.0, 60.0), (60.0, 0.1), (0.1, math.inf), (0.1, float("nan"))]:
        with pytest.raises(ValueError, match="band"):
            integration_segments(bare_form(poles, np.array([10.0])), band)


def oscillator_model(zeta: float, fn: float) -> LinearModel:
    """Unit oscillator ``x'' + 2 zeta w_n x' + w_n^2 x = u`` driven by the front road,
    output ``x'``, beside three other well-damped oscillators that are not observed."""
    A = np.zeros((8, 8))
    for k, (z, f) in enumerate([(zeta, fn), (0.3, 1.3), (0.2, 11.0), (0.5, 17.0)]):
        wn = 2 * np.pi * f
        A[2 * k, 2 * k + 1] = 1.0
        A[2 * k + 1, 2 * k] = -wn * wn
        A[2 * k + 1, 2 * k + 1] = -2 * z * wn
    B = np.zeros((8, 2))
    B[1, 0] = 1.0
    C = np.zeros((1, 8))
    C[0, 1] = 1.0
    return LinearModel(np.array([20.0]), A[None], B[None], C[None], np.zeros((1, 1, 2)),
                       ("v",), WHEELBASE)


@pytest.mark.parametrize("zeta", [1e-12, 1e-10, 1e-8, 1.5e-8, 1e-6, 1e-4, 1e-2])
def test_variance_at_vanishing_damping_matches_closed_form(zeta: float) -> None:
    """``integral |H|^2 G df`` with ``H = s / (s^2 + 2 zeta w_n s + w_n^2)`` and the
    ISO 8608 ``G = c / f^2`` is ``c (2 pi)^2 / (2 pi) pi / (4 zeta w_n^3)`` (Crandall
    and Mark eq. 2.58), less the tails outside the band, bounded by
    ``c 2 pi (w_1 / (w_n^2 - w_1^2)^2 + 1 / (3 (w_2 - w_n)^3))``."""
    fn = 5.6175
    model = oscillator_model(zeta, fn)
    gd0, band = 1.0, (0.1, 60.0)
    v = float(model.speed[0])
    c = gd0 * (v * 0.1) ** 2 / v                                 # G_zr = c f^-2
    wn = 2 * np.pi * fn
    # zeta w_n is the decay rate -Re(lambda); at zeta = 1e-12 the eigen-solver's absolute
    # error eps ||A|| would be a good part of it, so the closed form takes the root as
    # computed.
    lam = np.linalg.eigvals(model.A[0])
    sigma = -float(lam[np.argmin(np.abs(lam - (-zeta * wn + 1j * wn)))].real)
    exact = c * 2 * np.pi * np.pi / (4 * sigma * wn ** 2)
    w1, w2 = 2 * np.pi * band[0], 2 * np.pi * band[1]
    tail = c * 2 * np.pi * (w1 / (wn * wn - w1 * w1) ** 2 + 1 / (3 * (w2 - wn) ** 3))
    with time_limit():
        got = float(variance_density(model, gd0, band)[0, 0])
    assert abs(got - exact) <= tail + 2e-5 * exact


def test_zero_damping_is_unstable_and_finite() -> None:
    """A root on the imaginary axis (damping exactly 0): the march ends, the density is
    a number, and the mode is flagged unstable (it never decays)."""
    from aeroride_cli.model.modes import modal_analysis

    model = oscillator_model(0.0, 5.6175)
    assert np.any(np.linalg.eigvals(model.A[0]).real == 0.0)
    with time_limit():
        got = variance_density(model, 1.0, (0.1, 60.0))[0, 0]
    assert np.isfinite(got) and got > 0
    modes = modal_analysis(model, 1.2, 1.6)
    assert modes.any_unstable[0]


def test_march_cap_raises_a_computation_error_naming_the_speed(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """With the step cap forced low, the march stops with a ComputationError that names
    the speed in km/h (the cap is a guard; the bound above keeps real bands under it)."""
    from aeroride_cli.errors import ComputationError

    monkeypatch.setattr(response, "_MAX_MARCH_STEPS", 5)
    poles = np.array([[STALL_ROOT, STALL_ROOT.conjugate(), -1 + 20j, -1 - 20j, -1, -2, -3, -4]])
    with pytest.raises(ComputationError, match=r"62\.5 km/h"):
        integration_segments(bare_form(poles, np.array([62.5 / 3.6])), (0.1, 60.0))
