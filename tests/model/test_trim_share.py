"""Sharing one trim between setups that differ only in damping, masses or inertia.

Reference: the trim equations of docs/model.md, ``F_w(x) = q S L(h)`` with
``h = h0 - x - F_w / k_t``, contain no damping, mass or inertia, so the suspension
travels must be the same numbers; every quantity derived from the travels that does
involve the masses or the CG position (tyre loads, the tyre-lift flag, heave, pitch) is
checked against a trim solved directly for each car.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from aeroride_cli.model.car import Car, speed_grid
from aeroride_cli.model.trim import find_operating_point, shared_trim, trim_key
from tests.cars import f3_like
from tests.model.helpers import assert_same_trim

SPEEDS = speed_grid(5 / 3.6, 235 / 3.6)


def _variants(car: Car) -> dict[str, Car]:
    return {
        "damping": car.replace(front=dataclasses.replace(car.front, damping=car.front.damping * 2),
                               rear=dataclasses.replace(car.rear, damping=car.rear.damping / 3)),
        "sprung_mass": car.replace(sprung_mass=car.sprung_mass * 1.3),
        "pitch_inertia": car.replace(pitch_inertia=car.pitch_inertia * 0.7),
        "unsprung_mass": car.replace(rear=dataclasses.replace(car.rear,
                                                              unsprung_mass=car.rear.unsprung_mass
                                                              * 1.5)),
        "cg": car.replace(cg_to_front_axle=car.cg_to_front_axle * 1.1),
    }


@pytest.mark.parametrize("what", ["damping", "sprung_mass", "pitch_inertia", "unsprung_mass",
                                  "cg"])
def test_shared_trim_equals_the_trim_solved_for_the_car(what: str) -> None:
    """Same trim key, and the shared trim equals find_operating_point of the variant bit
    for bit (every field, flags included)."""
    car = f3_like("road")
    other = _variants(car)[what]
    assert trim_key(other) == trim_key(car)
    assert_same_trim(shared_trim(other, find_operating_point(car, SPEEDS)),
          find_operating_point(other, SPEEDS))


def test_tyre_lift_flag_follows_the_mass_of_the_car_sharing_the_trim() -> None:
    """A front-lifting aero map (C_m lowered by 1.5): the full-mass car keeps its tyres
    on the road, the same car at 30 % of the sprung mass lifts its front tyres at the
    top speeds (static weight share g m_s b / L + m_u g below the aero lift). Sharing
    the heavy car's trim must flag exactly the speeds the light car's own solve flags."""
    car = f3_like("road")
    assert car.aero.cm is not None
    lifting = car.replace(aero=dataclasses.replace(
        car.aero, cm=dataclasses.replace(car.aero.cm, c0=car.aero.cm.c0 - 1.5)))
    light = lifting.replace(sprung_mass=lifting.sprung_mass * 0.3)
    heavy_trim = find_operating_point(lifting, SPEEDS)
    own = find_operating_point(light, SPEEDS)
    assert not heavy_trim.tyre_lift.any() and own.tyre_lift.any()
    shared = shared_trim(light, heavy_trim)
    assert_same_trim(shared, own)
    # closed forms: same travels, so the same aero axle loads; the tyre loads differ by
    # the static weight share g (m_light - m_heavy) b / L, and a tyre lifts where its
    # load is negative
    ok = shared.converged
    diff = 9.80665 * (light.sprung_mass - lifting.sprung_mass) * light.b / light.wheelbase
    np.testing.assert_allclose((shared.tyre_load_front - heavy_trim.tyre_load_front)[ok],
                               diff, rtol=1e-9)
    assert np.array_equal(shared.tyre_lift[ok],
                          ((shared.tyre_load_front < 0) | (shared.tyre_load_rear < 0))[ok])


@pytest.mark.parametrize("change", [
    {"ride_height_front": 0.021},
    {"front": "spring_rate"},
    {"rear": "tyre_rate"},
    {"rear": "bump_gap"},
])
def test_trim_key_changes_with_what_the_trim_depends_on(change: dict[str, object]) -> None:
    car = f3_like("road")
    if "ride_height_front" in change:
        other = car.replace(ride_height_front=0.021)
    else:
        (axle, name), = change.items()
        a = getattr(car, axle)
        other = car.replace(**{axle: dataclasses.replace(a, **{name: getattr(a, name) * 1.1
                                                                + 1e-4})})
    assert trim_key(other) != trim_key(car)
