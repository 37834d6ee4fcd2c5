"""Families of manikins: who to plan a task for, from a published anthropometric survey.

A family is a list of :class:`Member` (sex, stature, body mass, strength percentile), each planned
as the task with its ``[figure]`` and ``strength.percentile`` overridden (:mod:`manikin.batch`).

The survey is ANSUR II: Gordon, C. C. et al. (2014). *2012 Anthropometric Survey of U.S. Army
Personnel: Methods and Summary Statistics*. Natick/TR-15/007, U.S. Army Natick Soldier RD&E
Center. The figures below are computed from its public data files (``ANSUR II MALE Public.csv``,
4082 men; ``ANSUR II FEMALE Public.csv``, 1986 women; stature in mm, weight in 0.1 kg),
unweighted, SDs with n - 1:

======  =========================  ======================  ==================
sex     stature mean (SD), mm      weight mean (SD), kg    r(stature, weight)
======  =========================  ======================  ==================
men     1756.2 (68.6)              85.52 (14.22)           0.469
women   1628.5 (64.2)              67.76 (10.98)           0.534
======  =========================  ======================  ==================

(Their empirical 5th / 50th / 95th stature percentiles: men 1648 / 1755 / 1870 mm, women
1525 / 1626 / 1740 mm; the normal model used here gives 1643 / 1756 / 1869 and 1523 / 1629 /
1734.)

* A **named member** ``pN_sex`` (N from 1 to 99) has the stature of the Nth percentile of its sex
  (normal model) and the mass expected at that stature (the regression of weight on stature,
  ``mean_w + r sd_w z``): stature and mass correlated as the survey gives, not both at the same
  percentile (a 5th-percentile woman in stature is not also a 5th-percentile woman in weight).
* **Boundary manikins** (the boundary case method of Brolin, E., Högberg, D. & Hanson, L.
  (2012). Description of boundary case methodology for anthropometric diversity consideration.
  *Int J Human Factors Modelling and Simulation* 3(2), 204-223; as in IMMA): points evenly spaced
  in angle on the ellipse of the bivariate normal of stature and mass that holds ``coverage`` of
  the population, along its principal axes, and optionally its centre.

Strength is the strength model's: a member's ``strength_percentile`` (default 50) sets its
capacities; the ergonomics report also gives the share of the population able to produce each
torque, whatever the member's own percentile.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from statistics import NormalDist
from typing import Any

from manikin.batch import NAME_RULE, valid_name

SURVEY = "ANSUR II (Gordon et al. 2014), public data files, unweighted"


@dataclass(frozen=True)
class SexStats:
    """The survey's stature and weight statistics for one sex."""

    stature_mean_m: float
    stature_sd_m: float
    mass_mean_kg: float
    mass_sd_kg: float
    r: float


ANSUR_II: dict[str, SexStats] = {
    "male": SexStats(1.7562, 0.0686, 85.52, 14.22, 0.469),
    "female": SexStats(1.6285, 0.0642, 67.76, 10.98, 0.534),
}
"""Stature (m) and weight (kg) mean and SD, and their correlation, by sex (see the module's table)."""


DEFAULT_MEMBERS = ("p5_female", "p50_female", "p50_male", "p95_male")
"""The family planned when neither the task nor the command line names one."""


class FamilyError(ValueError):
    """A family that cannot be built: the message names the key and what would be valid."""


@dataclass(frozen=True)
class Member:
    """One manikin of a family."""

    name: str
    sex: str
    stature_m: float
    mass_kg: float
    strength_percentile: float
    origin: str
    """How it was chosen (``p5 stature, ANSUR II``, ``boundary 90 %, point 3``, ``given``)."""

    def overrides(self) -> dict[str, str]:
        """The task overrides that make the task's figure this member."""
        return {
            "figure.sex": f'"{self.sex}"',
            "figure.stature_m": repr(round(self.stature_m, 4)),
            "figure.mass_kg": repr(round(self.mass_kg, 2)),
            "strength.percentile": repr(float(self.strength_percentile)),
        }

    def as_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "sex": self.sex,
            "stature_m": round(self.stature_m, 4),
            "mass_kg": round(self.mass_kg, 2),
            "strength_percentile": self.strength_percentile,
            "origin": self.origin,
        }


_NAMED = re.compile(r"^p([1-9][0-9]?)_(male|female)$")


def named_member(name: str, strength_percentile: float = 50.0, key: str = "family.members") -> Member:
    """The member ``pN_sex``: the Nth stature percentile of that sex and its expected mass."""
    m = _NAMED.match(name)
    if not m:
        raise FamilyError(
            f"{key}: `{name}` is not a named member; names read pN_sex, N from 1 to 99 "
            "(p5_female, p50_male, p95_male, ...)"
        )
    n, sex = int(m.group(1)), m.group(2)
    s = ANSUR_II[sex]
    z = NormalDist().inv_cdf(n / 100.0)
    return Member(
        name=name,
        sex=sex,
        stature_m=s.stature_mean_m + z * s.stature_sd_m,
        mass_kg=s.mass_mean_kg + s.r * s.mass_sd_kg * z,
        strength_percentile=strength_percentile,
        origin=f"p{n} stature of {sex}s, mass expected at it; {SURVEY}",
    )


def boundary_members(
    sexes: list[str], coverage: float, points: int, centre: bool, strength_percentile: float
) -> list[Member]:
    """Boundary manikins of each sex: ``points`` points on the ellipse holding ``coverage`` of the
    survey's bivariate normal of stature and mass, starting on its major axis (tall and heavy),
    and its centre where ``centre``."""
    radius = math.sqrt(-2.0 * math.log(1.0 - coverage))
    out: list[Member] = []
    for sex in sexes:
        s = ANSUR_II[sex]
        if centre:
            out.append(
                Member(
                    f"{sex}_centre",
                    sex,
                    s.stature_mean_m,
                    s.mass_mean_kg,
                    strength_percentile,
                    f"centre of {sex}s; {SURVEY}",
                )
            )
        for k in range(points):
            theta = 2.0 * math.pi * k / points
            # principal axes of the correlation matrix: (1, 1) / sqrt 2 with variance 1 + r,
            # (1, -1) / sqrt 2 with variance 1 - r
            u1 = radius * math.cos(theta) * math.sqrt(1.0 + s.r)
            u2 = radius * math.sin(theta) * math.sqrt(1.0 - s.r)
            zh = (u1 + u2) / math.sqrt(2.0)
            zw = (u1 - u2) / math.sqrt(2.0)
            out.append(
                Member(
                    f"{sex}_boundary_{k + 1}",
                    sex,
                    s.stature_mean_m + zh * s.stature_sd_m,
                    s.mass_mean_kg + zw * s.mass_sd_kg,
                    strength_percentile,
                    f"boundary {coverage * 100:g} % ellipse of {sex}s, point {k + 1} of {points}; {SURVEY}",
                )
            )
    return out


def _number(d: dict[str, Any], key: str, where: str, lo: float, hi: float) -> float:
    v = d[key]
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise FamilyError(f"{where}.{key}: `{v!r}` is not a number")
    if not lo <= v <= hi:
        raise FamilyError(f"{where}.{key}: {v} is outside {lo} to {hi}")
    return float(v)


def family_of(table: dict[str, Any] | None, names: list[str] | None = None) -> list[Member]:
    """The family of a task's ``[family]`` table (``None``: none), or of ``names`` from the command
    line (they replace the table's named members); :data:`DEFAULT_MEMBERS` where neither gives any.
    Names are unique."""
    table = dict(table or {})
    sp = 50.0
    if "strength_percentile" in table:
        sp = _number(table, "strength_percentile", "family", 0.001, 99.999)
    members: list[Member] = []
    given = names if names is not None else list(table.get("members", []))
    for i, n in enumerate(given):
        members.append(named_member(str(n), sp, f"family.members[{i}]"))
    for i, m in enumerate(table.get("member", []) if names is None else []):
        where = f"family.member[{i}]"
        for k in ("name", "sex", "stature_m", "mass_kg"):
            if k not in m:
                raise FamilyError(f"{where}: `{k}` is missing")
        if m["sex"] not in ANSUR_II:
            raise FamilyError(f'{where}.sex: `{m["sex"]}` is not "male" or "female"')
        name = str(m["name"])
        if not valid_name(name):
            raise FamilyError(f"{where}.name: `{name}` names a folder, so it must be {NAME_RULE}")
        members.append(
            Member(
                name,
                m["sex"],
                _number(m, "stature_m", where, 0.5, 2.5),
                _number(m, "mass_kg", where, 10.0, 300.0),
                _number(m, "strength_percentile", where, 0.001, 99.999) if "strength_percentile" in m else sp,
                "given in the task",
            )
        )
    b = table.get("boundary") if names is None else None
    if b is not None:
        sexes = list(b.get("sex", ["female", "male"]))
        for s in sexes:
            if s not in ANSUR_II:
                raise FamilyError(f'family.boundary.sex: `{s}` is not "male" or "female"')
        coverage = _number(b, "coverage", "family.boundary", 0.01, 0.999) if "coverage" in b else 0.90
        points = int(_number(b, "points", "family.boundary", 1, 64)) if "points" in b else 8
        members.extend(boundary_members(sexes, coverage, points, bool(b.get("centre", True)), sp))
    if not members:
        members = [named_member(n, sp) for n in DEFAULT_MEMBERS]
    seen: set[str] = set()
    for m in members:
        if m.name in seen:
            raise FamilyError(f"family: the member name `{m.name}` is used twice")
        seen.add(m.name)
    return members
