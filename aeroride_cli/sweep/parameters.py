"""Swept parameters: aliases and key paths of the setup file, values and default ranges.

A parameter is named by an alias (:data:`ALIASES`: ``rear_gap``, ``front_spring``,
``cm_scale``...) or by a key path of the setup file (``rear.bump_stop.gap``,
``front.bump_stop.coefficients.0``). Values are in *file units* (mm, N/mm, N s/m; a
factor for ``cm_scale``) and are applied to the setup mapping of
:func:`aeroride_cli.io.setup_to_dict`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from aeroride_cli.errors import InputError
from aeroride_cli.params import ALIAS_UNITS, ALIASES
from aeroride_cli.units import clean

# ALIASES: short names of the swept parameters -> key path of the setup file (file
# units); ``cm_scale`` has no key path: it multiplies every ``aero.cm`` coefficient.

__all__ = ["ALIASES", "ALIAS_UNITS", "CM_SCALE", "MAX_VALUES", "Param", "PathKey",
           "aliases_hint", "default_values", "param_value", "parse_values", "resolve_param",
           "set_param", "spec_error"]

CM_SCALE = "cm_scale"
#: Most values of one parameter, and most variants of one sweep.
MAX_VALUES = 10_000
#: Offsets of the default range of gaps and ride heights. [mm]
LENGTH_OFFSETS = (-4.0, -2.0, 0.0, 2.0, 4.0)
#: Factors of the default range of rates, damping and other non-zero values.
RATE_FACTORS = (0.8, 0.9, 1.0, 1.1, 1.2)
#: Default values of ``cm_scale`` (the paper's C_m -/+ 2 %).
CM_SCALE_VALUES = (0.98, 1.0, 1.02)

PathKey = tuple[str | int, ...]


def aliases_hint() -> str:
    """The sentence listing the valid ``--param`` names, appended to sweep errors."""
    return ("valid --param aliases: " + ", ".join(ALIASES)
            + "; or a key path of the setup file such as rear.bump_stop.gap, aero.cz.c0 or "
              "front.bump_stop.coefficients.0")


def spec_error(message: str, key: str = "--param") -> InputError:
    """An InputError of a sweep option, the valid aliases appended to the message."""
    return InputError(f"{message}; {aliases_hint()}", key=key)


@dataclass(frozen=True)
class Param:
    """A swept parameter.

    Attributes
    ----------
    name : str
        As given (an alias or a key path): the ``param`` column.
    path : tuple
        Key path in the setup mapping (``("rear", "bump_stop", "gap")``); empty for
        ``cm_scale``.
    kind : {'gap', 'ride_height', 'scale', 'value'}
        Decides the default range (:func:`default_values`).
    """

    name: str
    path: PathKey
    kind: str

    @property
    def dotted(self) -> str:
        """The key path as text (``rear.bump_stop.gap``; ``cm_scale`` for the scale)."""
        return ".".join(str(p) for p in self.path) if self.path else self.name


def _parse_path(text: str) -> PathKey:
    norm = re.sub(r"\[(\d+)\]", r".\1", text.strip())
    parts = norm.split(".")
    if not norm or any(not p for p in parts):
        raise spec_error(f"unknown parameter {text!r}: not an alias and not a key path")
    return tuple(int(p) if p.isdigit() else p for p in parts)


def _walk(data: Any, path: PathKey, name: str) -> Any:
    node = data
    for depth, part in enumerate(path):
        where = ".".join(str(p) for p in path[:depth]) or "the top level"
        if isinstance(node, dict) and isinstance(part, str):
            if part not in node:
                keys = ", ".join(map(str, node)) or "none"
                raise spec_error(f"unknown parameter {name!r}: no key {part!r} in {where} "
                                  f"(keys there: {keys})")
            node = node[part]
        elif isinstance(node, list) and isinstance(part, int):
            if part >= len(node):
                raise spec_error(f"unknown parameter {name!r}: {where} has {len(node)} "
                                  f"entries (index 0..{len(node) - 1})")
            node = node[part]
        else:
            raise spec_error(f"unknown parameter {name!r}: {where} has no entry {part!r}")
    return node


def resolve_param(name: str, setup: Mapping[str, Any]) -> Param:
    """The parameter named by an alias or a key path of the setup file.

    Parameters
    ----------
    name : str
        An alias of :data:`ALIASES` or a dotted key path (``rear.bump_stop.gap``,
        ``front.bump_stop.coefficients.0`` or ``coefficients[0]``).
    setup : mapping
        The baseline setup mapping (:func:`aeroride_cli.io.setup_to_dict`).

    Returns
    -------
    Param

    Raises
    ------
    InputError
        For a name that is neither an alias nor the path of a number in the setup; the
        message lists the valid aliases.
    """
    name = name.strip()
    if name in ALIASES:
        target = ALIASES[name]
        if target is None:
            return Param(name, (), "scale")
        path = _parse_path(target)
    else:
        path = _parse_path(name)
        if len(path) == 1 and path[0] not in setup:
            import difflib

            close = difflib.get_close_matches(name, list(ALIASES), n=1)
            hint = f" (did you mean {close[0]}?)" if close else ""
            raise spec_error(f"unknown parameter {name!r}{hint}: not an alias and not a key "
                              "path of the setup file")
    value = _walk(setup, path, name)
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise spec_error(f"parameter {name!r} is not a number in the setup file "
                          f"(it holds {value!r}); only numbers can be swept")
    dotted = ".".join(str(p) for p in path)
    if dotted.endswith("bump_stop.gap"):
        kind = "gap"
    elif dotted.startswith("static_ride_height."):
        kind = "ride_height"
    else:
        kind = "value"
    return Param(name, path, kind)


def param_value(setup: Mapping[str, Any], param: Param) -> float:
    """The baseline value of a parameter in file units (1.0 for ``cm_scale``)."""
    if not param.path:
        return 1.0
    return float(_walk(setup, param.path, param.name))


def set_param(setup: dict[str, Any], param: Param, value: float) -> None:
    """Set a parameter in a setup mapping, in place (file units).

    ``cm_scale`` multiplies every coefficient of ``aero.cm``. With an aerobalance map
    (``aero.ab``, ``C_m = (AB - 1) C_z``) the same scaling of ``C_m`` is
    ``AB' = 1 + k (AB - 1)``: ``ab.c0' = 1 + k (ab.c0 - 1)`` and every other ``ab``
    coefficient times ``k``; ``C_z`` is unchanged. This is exact: the polynomial of
    ``C_m`` is scaled by ``k`` at every ride height.
    """
    if not param.path:
        if value == 1.0:
            return
        aero = setup["aero"]
        if aero.get("cm") is not None:
            aero["cm"] = {k: v * value for k, v in aero["cm"].items()}
        else:
            aero["ab"] = {k: (1.0 + value * (v - 1.0) if k == "c0" else v * value)
                          for k, v in aero["ab"].items()}
        return
    node: Any = setup
    for part in param.path[:-1]:
        node = node[part]
    node[param.path[-1]] = float(value)


def parse_values(text: str, param: str = "") -> list[float]:
    """Values of ``--values``: ``V1,V2,...`` or ``start:stop:step`` (stop included).

    Raises
    ------
    InputError
        For text that is not a list of finite numbers or a valid range; the message
        lists the valid aliases.
    """
    what = f"{text!r}" + (f" ({param})" if param else "")
    raw = text.strip()
    if not raw:
        raise spec_error(f"{what}: no values given", key="--values")
    if ":" in raw:
        parts = raw.split(":")
        if len(parts) != 3:
            raise spec_error(f"{what}: a range is start:stop:step", key="--values")
        try:
            start, stop, step = (float(p) for p in parts)
        except ValueError:
            raise spec_error(f"{what}: start, stop and step must be numbers",
                              key="--values") from None
        if not all(math.isfinite(x) for x in (start, stop, step)) or step == 0:
            raise spec_error(f"{what}: start, stop and step must be finite, step non-zero",
                              key="--values")
        span = (stop - start) / step
        if span < -1e-9:
            raise spec_error(f"{what}: the step goes away from stop", key="--values")
        n = int(math.floor(span + 1e-9)) + 1
        if n > MAX_VALUES:
            raise spec_error(f"{what}: {n} values (at most {MAX_VALUES})", key="--values")
        return [clean(start + i * step) for i in range(n)]
    out = []
    for item in raw.split(","):
        try:
            x = float(item)
        except ValueError:
            raise spec_error(f"{what}: {item.strip()!r} is not a number",
                              key="--values") from None
        if not math.isfinite(x):
            raise spec_error(f"{what}: {item.strip()!r} is not finite", key="--values")
        out.append(x)
    if len(out) > MAX_VALUES:
        raise spec_error(f"{what}: {len(out)} values (at most {MAX_VALUES})", key="--values")
    return out


def default_values(param: Param, base: float) -> list[float]:
    """A sensible range around the baseline value (file units).

    Gaps and ride heights: the baseline -4, -2, 0, +2, +4 mm, values below 0 (gaps)
    or at or below 0 (ride heights) dropped and replaced above, so there are always
    5 values. ``cm_scale``: 0.98, 1.0, 1.02. Anything else: the baseline times 0.8,
    0.9, 1.0, 1.1, 1.2.

    Raises
    ------
    InputError
        For a zero baseline value of a generic key path (no scale to vary around).
    """
    if param.kind == "scale":
        return list(CM_SCALE_VALUES)
    if param.kind in ("gap", "ride_height"):
        def ok(x: float) -> bool:
            return x >= 0 if param.kind == "gap" else x > 0

        vals = [base if d == 0 else clean(base + d) for d in LENGTH_OFFSETS]
        vals = [v for v in vals if ok(v)]
        while len(vals) < len(LENGTH_OFFSETS):
            vals.append(clean(vals[-1] + 2.0))
        return vals
    if base == 0:
        raise spec_error(f"{param.name} is 0 in the setup: there is no default range "
                          "around it, give --values", key="--values")
    return [base if f == 1.0 else clean(base * f) for f in RATE_FACTORS]
