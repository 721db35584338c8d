"""Small SI cars for tests, built directly as model dataclasses (no files)."""

from __future__ import annotations

from aeroride_cli.model.car import AeroMap, Axle, Car, Poly2


def test_aero(reference: str = "road", scale: float = 1.0) -> AeroMap:
    """A ground-effect map like the docs/cli.md example (ride heights in mm)."""
    return AeroMap(
        reference_area=1.0,
        cz=Poly2.from_mm(c0=2.8 * scale, hf=-0.02 * scale, hr=0.02 * scale, hr2=-0.0005 * scale),
        cm=Poly2.from_mm(c0=-1.6 * scale, hf=0.015 * scale, hr=-0.01 * scale,
                         hr2=0.0002 * scale),
        ride_height_reference=reference,  # type: ignore[arg-type]
    )


def f3_like(reference: str = "road", damping: float = 3000.0, aero_scale: float = 1.0) -> Car:
    """A Formula-3-like car with bump stops and aero (not the bundled setup)."""
    front = Axle(unsprung_mass=28.0, tyre_rate=260e3, spring_rate=140e3, motion_ratio=1.0,
                 damping=2 * damping, bump_gap=0.0, bump_coefficients=(300e3, 30e6, 0.0, 0.0))
    rear = Axle(unsprung_mass=32.0, tyre_rate=300e3, spring_rate=160e3, motion_ratio=1.0,
                damping=2 * damping, bump_gap=6e-3, bump_coefficients=(400e3, 40e6, 0.0, 0.0))
    return Car(sprung_mass=500.0, pitch_inertia=560.0, wheelbase=2.8, cg_to_front_axle=1.62,
               ride_height_front=0.020, ride_height_rear=0.036, front=front, rear=rear,
               aero=test_aero(reference, aero_scale), name="f3-like")


def no_aero() -> AeroMap:
    return AeroMap(reference_area=1.0, cz=Poly2(), cm=Poly2())
