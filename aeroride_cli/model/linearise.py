"""Analytic linearisation at every trim (paper section 3.2, docs/model.md).

``dx/dt = A x + B_f z_rf + B_r z_rr``, ``y = C x + D_f z_rf + D_r z_rr`` with state
``x = [z_s, theta, z_uf, z_ur, z_s', theta', z_uf', z_ur']`` (increments from the
trim). The derivatives are analytic: wheel rate of the spring + bump stop at the
trim travel, ride-height derivatives of the aero maps, and aero damping from the
induced angle of attack ``h_r,eff = h_r + (L/V)(z_s' - L theta') - (z_rf - z_rr)``
(paper eq. 21 with consistent signs; the ground-slope term with the ``road`` reference
only, see :func:`aeroride_cli.model.halfcar.ride_heights`). That term holds no state,
so it enters only the road-input columns ``B`` and ``D`` of the aero outputs: the map
sees ``h_f`` and ``h_r,eff``, which both fall by 1 per unit ``z_rf`` and do not depend
on ``z_rr``. Everything is batched over speeds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from aeroride_cli.model import aero as _aero
from aeroride_cli.model.car import Car
from aeroride_cli.model.trim import TrimResult

FloatArray = NDArray[np.float64]

#: Outputs of the linear model, in row order of ``C`` and ``D``, with their SI units.
OUTPUTS: tuple[str, ...] = (
    "pitch_moment",       # aero pitch moment M_a [N m]
    "aerobalance",        # AB [-]
    "cz",                 # C_z [-]
    "ride_height_front",  # h_f [m]
    "ride_height_rear",   # h_r [m]
    "tyre_load_front",    # dF_tf [N]
    "tyre_load_rear",     # dF_tr [N]
    "heave",              # z_s [m]
    "pitch",              # theta [rad]
    "body_front",         # z_s + a theta [m]
    "body_rear",          # z_s - b theta [m]
)


@dataclass(frozen=True)
class LinearModel:
    """Linear models at each speed.

    Attributes
    ----------
    speed : numpy.ndarray, shape (n,)
        [m/s]
    A : numpy.ndarray, shape (n, 8, 8)
    B : numpy.ndarray, shape (n, 8, 2)
        Columns: front road input ``z_rf``, rear road input ``z_rr``. [per m]
    C : numpy.ndarray, shape (n, p, 8)
    D : numpy.ndarray, shape (n, p, 2)
    outputs : tuple of str
        Output names (rows of C, D), see :data:`OUTPUTS`.
    wheelbase : float
        For the delay ``tau = L / V``. [m]
    """

    speed: FloatArray
    A: FloatArray
    B: FloatArray
    C: FloatArray
    D: FloatArray
    outputs: tuple[str, ...]
    wheelbase: float

    @property
    def B_f(self) -> FloatArray:
        return self.B[..., 0]

    @property
    def B_r(self) -> FloatArray:
        return self.B[..., 1]

    @property
    def D_f(self) -> FloatArray:
        return self.D[..., 0]

    @property
    def D_r(self) -> FloatArray:
        return self.D[..., 1]

    def output_index(self, name: str) -> int:
        """Row of an output in C and D."""
        return self.outputs.index(name)

    def select(self, names: tuple[str, ...]) -> LinearModel:
        """The same model restricted to some outputs."""
        rows = [self.output_index(n) for n in names]
        return LinearModel(self.speed, self.A, self.B, self.C[:, rows], self.D[:, rows],
                           tuple(names), self.wheelbase)


def linearize(car: Car, trim: TrimResult) -> LinearModel:
    """Linear state-space models at each trim of ``trim``.

    Parameters
    ----------
    car : Car
    trim : TrimResult
        Operating points from :func:`aeroride_cli.model.trim.find_operating_point`.
        Non-converged trims (NaN) give NaN matrices.

    Returns
    -------
    LinearModel
    """
    from aeroride_cli.model.suspension import wheel_rate

    v = trim.speed
    n = v.size
    a, b, L = car.a, car.b, car.wheelbase
    rho, S = car.aero.air_density, car.aero.reference_area
    qs = _aero.dynamic_pressure(v, rho) * S
    qs_lv = 0.5 * rho * S * L * v               # q S (L / V), finite at V = 0
    with np.errstate(divide="ignore"):
        lv = np.where(v > 0, L / np.where(v > 0, v, 1.0), 0.0)   # L / V, 0 at V = 0
    road = 1.0 if car.aero.ride_height_reference == "road" else 0.0

    c = _aero.coefficients(car.aero, trim.ride_height_front, trim.ride_height_rear)
    kw = np.stack([wheel_rate(trim.travel_front, car.front),
                   wheel_rate(trim.travel_rear, car.rear)], axis=-1)        # (n, 2)
    cw = np.array([car.front.damping, car.rear.damping])
    kt = np.array([car.front.tyre_rate, car.rear.tyre_rate])

    # Geometry (constant): suspension travel X q, ride heights Hq q, rake rate Hv q'.
    X = np.array([[-1.0, -a, 1.0, 0.0], [-1.0, b, 0.0, 1.0]])
    Hq = np.array([[1.0, a, 0.0, 0.0], [1.0, -b, 0.0, 0.0]])
    Hv = np.array([[0.0, 0.0, 0.0, 0.0], [1.0, -L, 0.0, 0.0]])     # times L/V
    Ps = np.array([[1.0, 1.0], [a, -b], [-1.0, 0.0], [0.0, -1.0]])
    Pa = np.array([[1.0, 1.0], [a, -b], [0.0, 0.0], [0.0, 0.0]])

    # Aero axle-load derivatives per unit ride height, (n, 2 loads, 2 heights).
    dFa = np.empty((n, 2, 2))
    dFa[:, 0, 0] = c.cz_hf + c.cm_hf
    dFa[:, 0, 1] = c.cz_hr + c.cm_hr
    dFa[:, 1, 0] = -c.cm_hf
    dFa[:, 1, 1] = -c.cm_hr
    stiff = qs[:, None, None] * dFa
    damp = qs_lv[:, None, None] * dFa

    # Generalised forces G(q, q', z_r) on [z_s, theta, z_uf, z_ur].
    Kq = (Ps * kw[:, None, :]) @ X - (Pa @ stiff) @ Hq
    Kq[:, 2, 2] -= kt[0]
    Kq[:, 3, 3] -= kt[1]
    Cq = (Ps * cw[None, :]) @ X - (Pa @ damp) @ Hv
    # Road -> map heights (h_f, h_r,eff): -road [[1, 0], [1, 0]] (the rear one through
    # h_r and the ground-slope term cancel on z_rr); the aero force on the body is
    # -Pa stiff times it. At V = 0 stiff is zero.
    Hr = np.array([[1.0, 0.0], [1.0, 0.0]])
    Er = road * ((Pa @ stiff) @ Hr)
    Er[:, 2, 0] += kt[0]
    Er[:, 3, 1] += kt[1]

    minv = 1.0 / np.array([car.sprung_mass, car.pitch_inertia,
                           car.front.unsprung_mass, car.rear.unsprung_mass])
    A = np.zeros((n, 8, 8))
    A[:, :4, 4:] = np.eye(4)
    A[:, 4:, :4] = minv[None, :, None] * Kq
    A[:, 4:, 4:] = minv[None, :, None] * Cq
    B = np.zeros((n, 8, 2))
    B[:, 4:, :] = minv[None, :, None] * Er

    # Outputs.
    p = len(OUTPUTS)
    C = np.zeros((n, p, 8))
    D = np.zeros((n, p, 2))

    def aero_row(row: int, g_f: FloatArray, g_r: FloatArray) -> None:
        C[:, row, :4] = g_f[:, None] * Hq[0] + g_r[:, None] * Hq[1]
        C[:, row, 4:] = (g_r * lv)[:, None] * Hv[1]
        D[:, row, 0] = -road * (g_f + g_r)
        D[:, row, 1] = 0.0

    aero_row(0, qs * L * c.cm_hf, qs * L * c.cm_hr)
    aero_row(1, c.ab_hf, c.ab_hr)
    aero_row(2, c.cz_hf, c.cz_hr)
    C[:, 3, :4] = Hq[0]
    D[:, 3, 0] = -road
    C[:, 4, :4] = Hq[1]
    D[:, 4, 1] = -road
    C[:, 5, 2] = -kt[0]
    D[:, 5, 0] = kt[0]
    C[:, 6, 3] = -kt[1]
    D[:, 6, 1] = kt[1]
    C[:, 7, 0] = 1.0
    C[:, 8, 1] = 1.0
    C[:, 9, :2] = [1.0, a]
    C[:, 10, :2] = [1.0, -b]
    return LinearModel(v, A, B, C, D, OUTPUTS, L)
