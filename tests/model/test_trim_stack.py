"""Trimming several cars as one stack of speeds (``find_operating_points``).

Reference: the trim equations of docs/model.md are independent per speed and per car
(``F_w(x) = q S L(h)`` at each speed of each car), so solving many cars' speeds in one
vectorised Newton iteration must give every car exactly the numbers of its own solve
(``find_operating_point``, itself checked against the force balance in test_trim.py):
every field, flags included, bit for bit.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from aeroride_cli.model import trim as _trim
from aeroride_cli.model.car import Car, speed_grid
from aeroride_cli.model.trim import find_operating_point, find_operating_points
from tests.cars import f3_like
from tests.model.helpers import assert_same_trim
from tests.model.test_cubic_maps import cubic_car

SPEEDS = speed_grid(5 / 3.6, 235 / 3.6)


def _cars() -> list[Car]:
    """Springs, bump-stop gaps, static ride heights and aero levels that differ, two of
    them with floor contact at the top speeds (aero x3)."""
    base = f3_like()
    out = []
    for k, gap, h0, scale in [(1.0, 0.006, 0.030, 1.0), (0.6, 0.001, 0.030, 1.0),
                              (1.4, 0.012, 0.045, 1.0), (0.8, 0.004, 0.025, 3.0),
                              (1.0, 0.0, 0.040, 3.0)]:
        c = f3_like(aero_scale=scale)
        out.append(c.replace(
            ride_height_rear=h0,
            rear=dataclasses.replace(base.rear, spring_rate=base.rear.spring_rate * k,
                                     bump_gap=gap)))
    return out


def test_stacked_trims_equal_each_car_solved_alone() -> None:
    cars = _cars()
    stacked = find_operating_points(cars, SPEEDS)
    assert any(np.any(t.floor_contact) for t in stacked)
    for car, got in zip(cars, stacked, strict=True):
        assert_same_trim(got, find_operating_point(car, SPEEDS))


def test_stacked_trims_with_the_per_speed_continuation(monkeypatch: pytest.MonkeyPatch
                                                       ) -> None:
    """With the vectorised Newton cut to 3 iterations, speeds fail it and go through the
    continuation from the nearest converged lower speed of *the same car*: still each
    car's own numbers."""
    monkeypatch.setattr(_trim, "_MAX_ITER", 3)
    single = []
    orig = _trim._newton

    def spy(*args: object, **kw: object) -> object:
        qs = args[2]
        if np.size(qs) == 1:  # type: ignore[arg-type]
            single.append(1)
        return orig(*args, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(_trim, "_newton", spy)
    cars = _cars()
    stacked = find_operating_points(cars, SPEEDS)
    assert single, "the continuation did not run"
    for car, got in zip(cars, stacked, strict=True):
        assert_same_trim(got, find_operating_point(car, SPEEDS))


@pytest.mark.parametrize("form", ["cm", "ab"])
def test_mixed_maps_fall_back_to_one_car_at_a_time(form: str) -> None:
    """A cubic map beside quadratic ones (load matrices of another shape), or an ``ab``
    map (no load matrix): every car still gets its own trim."""
    cars = [*_cars()[:2], cubic_car(form=form)]
    for car, got in zip(cars, find_operating_points(cars, SPEEDS), strict=True):
        assert_same_trim(got, find_operating_point(car, SPEEDS))
