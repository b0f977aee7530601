"""Units of spec values and their conversion into an FMU variable's unit.

A unit is a dimension (exponents of kg, m, s, rad, the FMI 2.0 base units the project's FMUs
use) and a factor to SI: value_SI = factor * value. An FMU variable's unit comes from the
modelDescription's <UnitDefinitions> (BaseUnit exponents, factor, offset) when it has them, else
from the table below by name. A spec value in unit `u` for a variable in unit `v` converts when
both have the same dimension; anything else is an error naming the field (`x_g` in deg is a
dimension mismatch, not 0.14 m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Unit:
    name: str
    dim: tuple  # exponents of (kg, m, s, rad)
    factor: float  # to SI
    offset: float = 0.0  # SI = factor * value + offset

    def to_si(self, v: float) -> float:
        return self.factor * v + self.offset

    def from_si(self, v: float) -> float:
        return (v - self.offset) / self.factor


def _u(name, kg=0, m=0, s=0, rad=0, factor=1.0) -> Unit:
    return Unit(name, (kg, m, s, rad), factor)


DEG = math.pi / 180.0
KNOT = 1852.0 / 3600.0

TABLE = {u.name: u for u in [
    _u("1"), _u("-"), _u("%", factor=0.01),
    _u("m", m=1), _u("mm", m=1, factor=1e-3), _u("cm", m=1, factor=1e-2), _u("km", m=1, factor=1e3),
    _u("rad", rad=1), _u("deg", rad=1, factor=DEG),
    _u("s", s=1), _u("min", s=1, factor=60.0), _u("h", s=1, factor=3600.0),
    _u("m/s", m=1, s=-1), _u("kn", m=1, s=-1, factor=KNOT), _u("km/h", m=1, s=-1, factor=1 / 3.6),
    _u("m/s^2", m=1, s=-2), _u("m/s2", m=1, s=-2),
    _u("rad/s", s=-1, rad=1), _u("deg/s", s=-1, rad=1, factor=DEG),
    _u("rpm", s=-1, rad=1, factor=2 * math.pi / 60.0), _u("1/s", s=-1), _u("Hz", s=-1),
    _u("kg", kg=1), _u("g", kg=1, factor=1e-3),
    _u("N", kg=1, m=1, s=-2), _u("kN", kg=1, m=1, s=-2, factor=1e3),
    _u("J", kg=1, m=2, s=-2), _u("kJ", kg=1, m=2, s=-2, factor=1e3),
    _u("Wh", kg=1, m=2, s=-2, factor=3600.0), _u("W", kg=1, m=2, s=-3),
    _u("kg/m", kg=1, m=-1), _u("kg/m^3", kg=1, m=-3), _u("kg.m^2", kg=1, m=2),
    _u("kg.m^2/s^2", kg=1, m=2, s=-2),
    _u("kg.m", kg=1, m=1), _u("kg.m/rad", kg=1, m=1, rad=-1), _u("kg.m^2/rad", kg=1, m=2, rad=-1),
    _u("N.m", kg=1, m=2, s=-2), _u("N.s/m", kg=1, s=-1),
]}

DIM_NAMES = ("kg", "m", "s", "rad")


def dim_text(dim: tuple) -> str:
    parts = [f"{n}^{e}" if e != 1 else n for n, e in zip(DIM_NAMES, dim) if e]
    return ".".join(parts) or "dimensionless"


class UnitError(ValueError):
    pass


def spec_unit(name: str) -> Unit:
    if name not in TABLE:
        raise UnitError(f"unknown unit {name!r} (known: {', '.join(TABLE)})")
    return TABLE[name]


def fmu_unit(md, var) -> Unit | None:
    """The unit of an FMU variable (None: the FMU declares none)."""
    name = var.unit or (var.declaredType.unit if var.declaredType is not None else None)
    if not name:
        return None
    for ud in md.unitDefinitions or []:
        if ud.name == name and ud.baseUnit is not None:
            b = ud.baseUnit
            if any(getattr(b, k, 0) for k in ("A", "K", "mol", "cd")):
                break  # not one of ours: fall back to the table (or "unknown")
            return Unit(name, (b.kg, b.m, b.s, b.rad), float(b.factor), float(b.offset))
    return TABLE.get(name, Unit(name, (None,), 1.0))  # (None,): only the same name converts


def converter(spec: str | None, target: Unit | None, where: str, var_name: str) -> tuple[Unit | None, callable]:
    """(the spec value's unit, f: spec value -> FMU value). No spec unit means the FMU's own."""
    if spec is None:
        return target, (lambda v: v)
    u = spec_unit(spec)
    if target is None:
        if u.dim == (0, 0, 0, 0) and u.factor == 1.0:
            return u, (lambda v: v)
        raise UnitError(f"{var_name} has no unit in the FMU's modelDescription, so {spec!r} cannot be "
                        "converted; give the value without unit")
    if target.dim == (None,):
        if spec == target.name:
            return u, (lambda v: v)
        raise UnitError(f"{var_name} is in {target.name!r}, which this tool cannot convert {spec!r} into")
    if u.dim != target.dim:
        raise UnitError(f"{spec!r} ({dim_text(u.dim)}) is not a unit of {var_name}, which is in "
                        f"{target.name!r} ({dim_text(target.dim)})")
    return u, (lambda v: target.from_si(u.to_si(v)))


def scale(spec: str | None, target: Unit | None) -> float:
    """Factor of a difference (std, span) from the spec's unit into the FMU's (no offsets)."""
    if spec is None or target is None or target.dim == (None,):
        return 1.0
    return spec_unit(spec).factor / target.factor
