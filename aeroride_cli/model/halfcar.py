"""Nonlinear equations of motion of the 4-DoF half car (docs/model.md).

State ``x = [z_s, theta, z_uf, z_ur, z_s', theta', z_uf', z_ur']``: increments from
the static (V = 0) equilibrium, ``z`` up, ``theta`` nose-up. Used for time-domain
checks of the linear model and for the finite-difference Jacobian test; the
analysis itself runs on :mod:`aeroride_cli.model.linearise`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from aeroride_cli.model import aero as _aero
from aeroride_cli.model.car import Car
from aeroride_cli.model.suspension import wheel_force

FloatArray = NDArray[np.float64]

def ride_heights(car: Car, x: FloatArray, z_rf: float, z_rr: float,
                 speed: float) -> tuple[float, float, float]:
    """Front, rear and effective rear ride heights of a state. [m]

    The effective rear height carries the induced angle of attack (paper eq. 21):
    ``h_r,eff = h_r + (L/V)(z_s' - L theta') - (z_rf - z_rr)``. The last term, with the
    ``road`` reference only, takes the heave-induced angle relative to the mean ground
    slope ``(z_rf - z_rr) / L`` over the wheelbase: the air follows undulations much
    longer than the car, so a car climbing a long hill at the hill's own slope sees no
    induced angle. With ``inertial`` the ground is flat and the term is zero. At
    ``V = 0`` there is no air flow and ``h_r,eff = h_r``.
    """
    a, b, L = car.a, car.b, car.wheelbase
    zs, th, vs, om = x[0], x[1], x[4], x[5]
    road = car.aero.ride_height_reference == "road"
    hf = car.ride_height_front + zs + a * th - (z_rf if road else 0.0)
    hr = car.ride_height_rear + zs - b * th - (z_rr if road else 0.0)
    if speed > 0:
        ground = (z_rf - z_rr) if road else 0.0
        hr_eff = hr + (L / speed) * (vs - L * om) - ground
    else:
        hr_eff = hr
    return hf, hr, hr_eff


def aero_loads(car: Car, x: FloatArray, z_rf: float, z_rr: float,
               speed: float) -> tuple[float, float, float]:
    """Front and rear aero axle loads [N] and aero pitch moment [N m] of a state."""
    hf, _, hr_eff = ride_heights(car, x, z_rf, z_rr, speed)
    c = _aero.coefficients(car.aero, hf, hr_eff)
    qs = float(_aero.dynamic_pressure(speed, car.aero.air_density)) * car.aero.reference_area
    f_af = qs * float(c.cz + c.cm)
    f_ar = -qs * float(c.cm)
    return f_af, f_ar, qs * car.wheelbase * float(c.cm)


def state_derivative(car: Car, x: FloatArray, z_rf: float, z_rr: float,
                     speed: float) -> FloatArray:
    """Right-hand side ``dx/dt`` of the nonlinear equations (docs/model.md).

    Parameters
    ----------
    car : Car
    x : numpy.ndarray, shape (8,)
        State. [m, rad, m, m, m/s, rad/s, m/s, m/s]
    z_rf, z_rr : float
        Road height under the front and rear tyre. [m]
    speed : float
        Vehicle speed. [m/s]
    """
    a, b = car.a, car.b
    zs, th, zuf, zur, vs, om, vuf, vur = x
    x_f = zuf - (zs + a * th)
    x_r = zur - (zs - b * th)
    v_f = vuf - (vs + a * om)
    v_r = vur - (vs - b * om)
    f_sf = float(wheel_force(x_f, car.front)) + car.front.damping * v_f
    f_sr = float(wheel_force(x_r, car.rear)) + car.rear.damping * v_r
    f_af, f_ar, _ = aero_loads(car, x, z_rf, z_rr, speed)
    acc_s = (f_sf + f_sr - f_af - f_ar) / car.sprung_mass
    acc_th = (a * (f_sf - f_af) - b * (f_sr - f_ar)) / car.pitch_inertia
    acc_uf = (-f_sf + car.front.tyre_rate * (z_rf - zuf)) / car.front.unsprung_mass
    acc_ur = (-f_sr + car.rear.tyre_rate * (z_rr - zur)) / car.rear.unsprung_mass
    return np.array([vs, om, vuf, vur, acc_s, acc_th, acc_uf, acc_ur])


def outputs(car: Car, x: FloatArray, z_rf: float, z_rr: float, speed: float) -> FloatArray:
    """Nonlinear outputs in the order of :data:`aeroride_cli.model.linearise.OUTPUTS`."""
    a, b = car.a, car.b
    hf, hr, hr_eff = ride_heights(car, x, z_rf, z_rr, speed)
    c = _aero.coefficients(car.aero, hf, hr_eff)
    qs = float(_aero.dynamic_pressure(speed, car.aero.air_density)) * car.aero.reference_area
    zs, th, zuf, zur = x[:4]
    return np.array([
        qs * car.wheelbase * float(c.cm),
        float(c.ab),
        float(c.cz),
        hf,
        hr,
        car.front.tyre_rate * (z_rf - zuf),
        car.rear.tyre_rate * (z_rr - zur),
        zs,
        th,
        zs + a * th,
        zs - b * th,
    ])
