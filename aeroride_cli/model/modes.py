"""Eigen-analysis of the linear models: frequency, damping, naming by mode shape
(docs/model.md).

A mode is *sprung* when ``|v_zbf| + |v_zbr| > |v_zuf| + |v_zur|`` (body points
``v_zbf = v_zs + a v_theta``, ``v_zbr = v_zs - b v_theta``); of the two sprung modes
the one with the larger front share is ``front_end_bounce`` (paper: front-end and
rear-end bounce, after Spinola Barbosa 2012), of the two unsprung ones the one with
the larger ``|v_zuf|`` share is ``front_hop``. Exactly two of each are chosen by
ranking, so every speed has the four names once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from aeroride_cli.model.linearise import LinearModel

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]
BoolArray = NDArray[np.bool_]

MODE_NAMES: tuple[str, ...] = ("front_end_bounce", "rear_end_bounce", "front_hop", "rear_hop")


@dataclass(frozen=True)
class Modes:
    """Modes at each speed, columns in the order of :data:`MODE_NAMES`.

    Attributes
    ----------
    speed : (n,) [m/s]
    eigenvalues : (n, 8) complex
        All eigenvalues of A. [1/s]
    frequency : (n, 4)
        Natural frequency ``|lambda| / 2 pi`` (overdamped: ``sqrt(l1 l2) / 2 pi``). [Hz]
    damping_ratio : (n, 4)
        ``-Re(lambda) / |lambda|`` (overdamped: ``>= 1``). [-]
    unstable : (n, 4)
        The mode does not decay (a root with a real part of zero or more: its
        variance over a road is unbounded).
    pole : (n, 4) complex
        Representative root of each mode (upper half-plane for oscillatory modes). [1/s]
    """

    speed: FloatArray
    eigenvalues: ComplexArray
    frequency: FloatArray
    damping_ratio: FloatArray
    unstable: BoolArray
    pole: ComplexArray

    @property
    def any_unstable(self) -> BoolArray:
        """Speeds with at least one unstable mode."""
        return np.any(self.unstable, axis=1)


def _shape_scores(vecs: ComplexArray, a: float, b: float) -> tuple[FloatArray, FloatArray,
                                                                    FloatArray]:
    """Sprung score, front share of the body, front share of the wheels."""
    zs, th, zuf, zur = vecs[..., 0, :], vecs[..., 1, :], vecs[..., 2, :], vecs[..., 3, :]
    bf = np.abs(zs + a * th)
    br = np.abs(zs - b * th)
    uf, ur = np.abs(zuf), np.abs(zur)
    body = bf + br
    wheel = uf + ur
    tot = np.where(body + wheel > 0, body + wheel, 1.0)
    sprung = (body - wheel) / tot
    front_body = bf / np.where(body > 0, body, 1.0)
    front_wheel = uf / np.where(wheel > 0, wheel, 1.0)
    return sprung, front_body, front_wheel


def modal_analysis(model: LinearModel, a: float, b: float,
                   eig: tuple[ComplexArray, ComplexArray] | None = None) -> Modes:
    """Eigenvalues, frequencies, damping ratios and names of the modes at each speed.

    Parameters
    ----------
    model : LinearModel
    a, b : float
        CG to front and rear axle, for the body points of the mode shapes. [m]
    eig : (eigenvalues (n, 8), eigenvectors (n, 8, 8)), optional
        A precomputed ``numpy.linalg.eig`` of ``model.A`` (NaN rows for NaN models).

    Returns
    -------
    Modes

    Notes
    -----
    The 8 roots of a speed first form four modes: each complex-conjugate pair is one
    mode, and real roots (overdamped modes) are paired by sprung score. The two most
    sprung modes are split by front share of the body, the other two by front share
    of the wheels. With the two roots ``l1, l2`` of a mode, ``w_n = sqrt(l1 l2)`` and
    ``zeta = -(l1 + l2) / (2 w_n)`` hold for a conjugate pair and a real pair alike.
    """
    if eig is None:
        eig = eigen(model.A)
    lam, vecs = eig
    sprung, front_body, front_wheel = _shape_scores(vecs, a, b)
    take = np.take_along_axis
    # Canonical order per speed: upper-half complex roots, then real roots by sprung
    # score (so the two roots of an overdamped mode sit side by side), then the
    # lower-half conjugates (the same modes again, ignored).
    scale = np.nanmax(np.abs(lam), axis=1, initial=1.0)[:, None]
    tol = 1e-9 * np.maximum(scale, 1.0)
    upper = lam.imag > tol
    real = np.abs(lam.imag) <= tol
    cat = np.where(upper, 0.0, np.where(real, 1.0, 2.0))
    sub = np.where(real, -np.nan_to_num(sprung, nan=-1.0), 0.0)
    order = np.lexsort((sub, cat), axis=-1)
    lam_o = take(lam, order, axis=1)
    sc = [take(x, order, axis=1) for x in (sprung, front_body, front_wheel)]
    n_osc = np.count_nonzero(upper, axis=1)[:, None]                 # (n, 1)
    j = np.arange(4)[None, :]
    osc = j < n_osc
    p1 = np.clip(np.where(osc, j, 2 * j - n_osc), 0, 7)
    p2 = np.clip(np.where(osc, j, 2 * j - n_osc + 1), 0, 7)
    l1 = take(lam_o, p1, axis=1)
    l2 = np.where(osc, np.conj(l1), take(lam_o, p2, axis=1))
    cand = [0.5 * (take(x, p1, axis=1) + take(x, p2, axis=1)) for x in sc]
    valid = np.all(np.isfinite(lam), axis=1)[:, None] & ((2 * j - n_osc + 1 < 8) | osc)
    # Name the four modes: the two most sprung by front share of the body, the
    # other two by front share of the wheels.
    rank = np.argsort(-np.nan_to_num(cand[0], nan=-np.inf), axis=1, kind="stable")
    fb = take(cand[1], rank, axis=1)
    fw = take(cand[2], rank, axis=1)
    s_ord = np.argsort(-np.nan_to_num(fb[:, :2], nan=0.0), axis=1, kind="stable")
    u_ord = np.argsort(-np.nan_to_num(fw[:, 2:], nan=0.0), axis=1, kind="stable") + 2
    final = take(rank, np.concatenate([s_ord, u_ord], axis=1), axis=1)  # FEB, REB, FH, RH
    l1 = take(l1, final, axis=1)
    l2 = take(l2, final, axis=1)
    ok = take(valid, final, axis=1)
    prod = (l1 * l2).real
    wn = np.sqrt(np.abs(prod))
    with np.errstate(divide="ignore", invalid="ignore"):
        zeta = -(l1 + l2).real / (2 * wn)
    freq = np.where(ok, wn / (2 * np.pi), np.nan)
    zeta = np.where(ok, zeta, np.nan)
    rep = np.where((l1.imag > l2.imag) | ((l1.imag == l2.imag) & (l1.real > l2.real)), l1, l2)
    unstable = ok & ((l1.real >= 0) | (l2.real >= 0))   # zero damping: never decays
    return Modes(model.speed, lam, freq, zeta, unstable, np.where(ok, rep, np.nan))


def eigen(A: FloatArray) -> tuple[ComplexArray, ComplexArray]:
    """Batched eigen-decomposition of finite matrices; NaN for non-finite ones."""
    n, k = A.shape[0], A.shape[-1]
    ok = np.all(np.isfinite(A), axis=(1, 2))
    lam = np.full((n, k), np.nan + 0j)
    vec = np.full((n, k, k), np.nan + 0j)
    if np.any(ok):
        sel = slice(None) if np.all(ok) else ok        # no masked copy when all are finite
        lam[sel], vec[sel] = np.linalg.eig(A[sel])
    return lam, vec


def unstable_ranges(speed: FloatArray, unstable: BoolArray) -> list[tuple[float, float]]:
    """Contiguous speed ranges ``[(v_start, v_end), ...]`` where ``unstable`` holds. [m/s]"""
    ranges: list[tuple[float, float]] = []
    start: float | None = None
    for v, u in zip(speed, unstable, strict=True):
        if u and start is None:
            start = float(v)
        if u:
            end = float(v)
        if not u and start is not None:
            ranges.append((start, end))
            start = None
    if start is not None:
        ranges.append((start, end))
    return ranges
