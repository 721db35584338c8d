"""Eigen-analysis of the linear models: frequency, damping, naming by mode shape
(docs/model.md).

A mode is *sprung* when ``|v_zbf| + |v_zbr| > |v_zuf| + |v_zur|`` (body points
``v_zbf = v_zs + a v_theta``, ``v_zbr = v_zs - b v_theta``); of the two sprung modes
the one with the larger front share is ``front_end_bounce`` (paper: front-end and
rear-end bounce, after Spinola Barbosa 2012), of the two unsprung ones the one with
the larger ``|v_zuf|`` share is ``front_hop``. Exactly two of each are chosen by
ranking, so every speed has the four names once.

:func:`track_modes` then follows the modes from one speed to the next by the
similarity of their shapes (modal assurance criterion), so that a mode keeps the
name the shape rule gave it at the lowest speed even where two modes cross in
frequency or exchange shape.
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
    shape : (n, 4, 4) complex, optional
        Eigenvector of the representative root as the vertical motions of the front
        body point, the rear body point, the front and the rear wheel (rows), one
        column per mode (NaN where there is no such mode). [m, normalised]
    """

    speed: FloatArray
    eigenvalues: ComplexArray
    frequency: FloatArray
    damping_ratio: FloatArray
    unstable: BoolArray
    pole: ComplexArray
    shape: ComplexArray | None = None

    @property
    def any_unstable(self) -> BoolArray:
        """Speeds with at least one unstable mode."""
        return np.any(self.unstable, axis=1)


def _shape_scores(vecs: ComplexArray, a: float | FloatArray, b: float | FloatArray
                  ) -> tuple[FloatArray, FloatArray, FloatArray]:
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


def modal_analysis(model: LinearModel, a: float | FloatArray, b: float | FloatArray,
                   eig: tuple[ComplexArray, ComplexArray] | None = None) -> Modes:
    """Eigenvalues, frequencies, damping ratios and names of the modes at each speed.

    Parameters
    ----------
    model : LinearModel
    a, b : float or (n, 1) array
        CG to front and rear axle, for the body points of the mode shapes (one row per
        speed when the models of several cars are stacked). [m]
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
    first = (l1.imag > l2.imag) | ((l1.imag == l2.imag) & (l1.real > l2.real))
    rep = np.where(first, l1, l2)
    unstable = ok & ((l1.real >= 0) | (l2.real >= 0))   # zero damping: never decays
    # Shape of the representative root, as body points and wheels.
    pos = np.where(first, take(p1, final, axis=1), take(p2, final, axis=1))
    col = take(order, pos, axis=1)                                    # (n, 4)
    v = take(vecs, np.broadcast_to(col[:, None, :], (col.shape[0], 8, 4)), axis=2)
    zs, th = v[:, 0], v[:, 1]
    shape = np.stack([zs + a * th, zs - b * th, v[:, 2], v[:, 3]], axis=1)
    shape = np.where(ok[:, None, :], shape, np.nan)
    return Modes(model.speed, lam, freq, zeta, unstable, np.where(ok, rep, np.nan), shape)


def modal_assurance(ref: ComplexArray, cur: ComplexArray) -> FloatArray:
    """Modal assurance criterion between the columns of two sets of mode shapes.

    ``MAC_ij = |r_i^H c_j|^2 / (|r_i|^2 |c_j|^2)``: 1 for proportional shapes, 0 for
    orthogonal ones.

    Parameters
    ----------
    ref, cur : (k, m) complex
        One shape per column.

    Returns
    -------
    (m, m) float
        Row ``i`` for shape ``i`` of ``ref``, column ``j`` for shape ``j`` of ``cur``.
    """
    cross = np.abs(ref.conj().T @ cur) ** 2
    nr = np.sum(np.abs(ref) ** 2, axis=0)
    nc = np.sum(np.abs(cur) ** 2, axis=0)
    den = np.outer(nr, nc)
    return np.asarray(np.where(den > 0, cross / np.where(den > 0, den, 1.0), 0.0), dtype=float)


def track_order(shape: ComplexArray) -> NDArray[np.intp]:
    """Column order that follows each mode from one speed to the next.

    At the first speed where every mode has a shape the order is kept (the shape
    rule's names); at each later such speed the modes are matched one-to-one to the
    previous one's by the largest total :func:`modal_assurance` (an assignment
    problem, :func:`scipy.optimize.linear_sum_assignment`). Speeds with a missing
    mode keep their own order and are skipped as a reference.

    Parameters
    ----------
    shape : (n, k, m) complex
        Mode shapes at increasing speeds (see :attr:`Modes.shape`).

    Returns
    -------
    (n, m) int
        ``order[i, j]``: the column at speed ``i`` that continues mode ``j``.
    """
    from scipy.optimize import linear_sum_assignment

    n, _, m = shape.shape
    order = np.tile(np.arange(m), (n, 1))
    ref: ComplexArray | None = None
    for i in range(n):
        cur = shape[i]
        if not np.all(np.isfinite(cur)):
            continue
        if ref is not None:
            _, cols = linear_sum_assignment(modal_assurance(ref, cur), maximize=True)
            order[i] = cols
        ref = cur[:, order[i]]
    return order


def track_modes(modes: Modes) -> Modes:
    """The modes with their columns followed across speed by shape continuity.

    The names (columns, in the order of :data:`MODE_NAMES`) are those of the shape
    rule of :func:`modal_analysis` at the lowest speed with all four modes; at each
    later speed every mode takes the name of the mode of the previous speed whose
    shape it resembles most (:func:`track_order`). The result depends on every speed
    before it, so apply it to the whole speed grid at once.

    Parameters
    ----------
    modes : Modes
        From :func:`modal_analysis`, with ``shape``, speeds increasing.

    Returns
    -------
    Modes
        Same speeds and eigenvalues, the per-mode columns reordered.
    """
    if modes.shape is None:
        raise ValueError("track_modes needs the mode shapes (Modes.shape)")
    order = track_order(modes.shape)
    take = np.take_along_axis
    shape = take(modes.shape, np.broadcast_to(order[:, None, :], modes.shape.shape), axis=2)
    return Modes(modes.speed, modes.eigenvalues, take(modes.frequency, order, axis=1),
                 take(modes.damping_ratio, order, axis=1), take(modes.unstable, order, axis=1),
                 take(modes.pole, order, axis=1), shape)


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
