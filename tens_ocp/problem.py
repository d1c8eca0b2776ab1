"""Named problems: parse and validate TOML problem files into :class:`Problem` objects.

A problem is a model (a built-in family with parameters, or the generic description of
anchors, bars and tendons), tendon limits, a path, boundary path speeds and solver
defaults. Every key is documented in ``problems/README.md``. Angles are in degrees with
keys that say so (``start_deg``); everything else is SI with the unit in the key name.

Bad input raises :class:`~tens_ocp.errors.ProblemFileError` with one line naming the file,
the table and key, and what is allowed.
"""

from __future__ import annotations

import math
import os
import re
import tomllib
from dataclasses import dataclass, field, replace
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import Any, Callable, Hashable, Iterator

import numpy as np

from .dips import refined_zeros
from .dynamics import PathDynamics
from .errors import ModelError, PathError, ProblemFileError
from .gridmap import map_eval
from .model.families import FAMILIES
from .model.spec import Anchor, Bar, ModelSpec, Tendon
from .model.tendon_model import TendonModel
from .path.base import GeometricPath
from .path.joint import joint_line
from .path.spline import END_CONDITIONS, KNOT_RULES, joint_spline
from .path.tube import Tube, cell_angle, helix_curve, helix_tube_path

__all__ = [
    "Problem",
    "Limits",
    "Boundary",
    "SolverDefaults",
    "PathSpec",
    "ALLOCATIONS",
    "PATH_KINDS",
    "MIN_GRID",
    "load_problem",
    "problem_from_dict",
    "list_problems",
    "problem_dirs",
]

ALLOCATIONS = ("inf", "2")
PATH_KINDS = ("joint-line", "joint-spline", "helix-tube")
_REQUIRED = object()
_LIST_AT_MOST = 5  # offending tendons named in one message
MIN_GRID = 3
"""Smallest path grid a problem file (or the CLI's ``--grid``) accepts: on 2 points toppra
and the convex method fail with messages that do not say why."""
CABLE_SAMPLES = 201
"""Uniform samples of s ∈ [0, 1] (both ends included) on which cable lengths are checked."""
MIN_CABLE_LENGTH_M = 1e-9
"""A cable shorter than this somewhere on the path has coinciding ends (no direction)."""
REPRESENTABLE = 1e150
"""Largest magnitude a quantity derived from a problem file may reach (SI units): the
path and its derivatives, G, the inertia and gravity terms u, v₂, v₀, the tendons'
largest generalized force and stiffness term, and the boundary speeds² with their
velocity forces, on the :data:`CABLE_SAMPLES` samples. Its square, 1e300, is still finite
in double precision (largest 1.8e308), so the products and squares the solvers form stay
finite; a file value that overflows them (e.g. ``mass_kg = 1e308``: ``u = M q′`` is finite
but ``v₂`` is not) is an error naming the key."""


# ---------------------------------------------------------------------------------------
# result types
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Limits:
    """Tendon limits (seed Theorem 1).

    Attributes
    ----------
    delta : float
        Saturation level δ ∈ (0, 1]: tensions must lie in
        ``[(1 − δ) f_y/2, (1 + δ) f_y/2]`` (δ = 1 is the whole admissible set A).
    allocation : {"inf", "2"}
        ``"inf"``: η free (η∞*, Theorem 2); ``"2"``: η = η₂* fixed (Corollary 2).
    min_tension_n : float or None
        Optional extra lower bound on every tension (keeps tendons taut), newtons.
    """

    delta: float = 1.0
    allocation: str = "inf"
    min_tension_n: float | None = None


@dataclass(frozen=True)
class Boundary:
    """Path speeds ṡ at the start and end of the path, in 1/s (s is dimensionless)."""

    start_speed_per_s: float = 0.0
    end_speed_per_s: float = 0.0


@dataclass(frozen=True)
class SolverDefaults:
    """Solver defaults of a problem: grid size and the methods ``compare`` runs."""

    grid: int = 1000
    methods: tuple[str, ...] = ()


@dataclass(frozen=True)
class PathSpec:
    """Validated path description: its kind and parameters in SI units (radians, metres).

    ``params`` by kind:

    - ``"joint-line"``: ``start``, ``end`` (ndarray, shape (n,));
    - ``"joint-spline"``: ``waypoints`` (ndarray, shape (K + 1, n)), ``knots`` (a rule
      name or a tuple of K + 1 values of s), ``end_condition``;
    - ``"helix-tube"``: the keyword arguments of
      :func:`tens_ocp.path.tube.helix_tube_path` (``helix_radius_m``, ``helix_pitch_m``,
      ``tube_radius_m``, ``cells``, ``stages``, ``arclength_start_m``,
      ``arclength_end_m``, ``bar_order``: the (cell, stage) of each model bar in
      coordinate order).
    """

    kind: str
    params: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Problem:
    """A named minimum-time reconfiguration problem.

    Attributes
    ----------
    name : str
        File stem (or the ``name`` given to :func:`problem_from_dict`).
    description : str
    source : str
        Where it came from (a file path or ``"<dict>"``), used in messages.
    model_spec : ModelSpec
    family : str or None
        Family name when the model is a built-in family.
    limits : Limits
    path_spec : PathSpec
    boundary : Boundary
    solver : SolverDefaults
    """

    name: str
    description: str
    source: str
    model_spec: ModelSpec
    family: str | None
    limits: Limits
    path_spec: PathSpec
    boundary: Boundary
    solver: SolverDefaults

    @cached_property
    def model(self) -> TendonModel:
        """The symbolic model, built once and cached."""
        return TendonModel(self.model_spec)

    @cached_property
    def path(self) -> GeometricPath:
        """The path ``q(s)``, built once and cached."""
        return build_path(self.path_spec)

    def with_limits(self, **changes: Any) -> "Problem":
        """A copy with some :class:`Limits` fields changed (the model is shared).

        Raises
        ------
        ProblemFileError
            If a changed value is not allowed (same rules as the ``[limits]`` table).
        ValueError
            If ``min_tension_n`` is not below the upper tension limit ``(1 + δ) f_y/2`` of
            every tendon (the message is the problem file's, without the file name).
        """
        current = {"delta": self.limits.delta, "allocation": self.limits.allocation,
                   "min_tension_n": self.limits.min_tension_n}
        unknown = set(changes) - set(current)
        if unknown:
            raise TypeError(f"unknown limit(s) {sorted(unknown)}; limits: {sorted(current)}")
        current.update(changes)
        tab = _Table({k: v for k, v in current.items() if v is not None}, "[limits]", self.source)
        limits, _ = _parse_limits(tab)
        msg = _min_tension_message(limits, self.model)
        if msg:
            raise ValueError(msg)
        new = replace(self, limits=limits)
        # model, path and path dynamics do not depend on the limits: share them
        new.__dict__["model"] = self.model
        new.__dict__["path"] = self.path
        new.__dict__["_cache"] = self.__dict__.setdefault("_cache", {})
        return new

    def cached(self, key: Hashable, compute: Callable[[], Any]) -> Any:
        """``compute()``, made once per ``key`` and kept on the problem (and shared with its
        :meth:`with_limits` variants: a key that depends on the limits must contain them)."""
        cache = self.__dict__.setdefault("_cache", {})
        if key not in cache:
            cache[key] = compute()
        return cache[key]

    def tension_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper tension limits (N), shape (m,) each.

        ``lower = max((1 − δ) f_y/2, min_tension_n)``, ``upper = (1 + δ) f_y/2``.
        """
        fy = self.model.yield_forces
        lo = (1.0 - self.limits.delta) * fy / 2.0
        if self.limits.min_tension_n is not None:
            lo = np.maximum(lo, self.limits.min_tension_n)
        return lo, (1.0 + self.limits.delta) * fy / 2.0


# ---------------------------------------------------------------------------------------
# table reader with precise messages
# ---------------------------------------------------------------------------------------
class _Table:
    """Reads keys from one TOML table, remembering which were used."""

    def __init__(self, data: Any, where: str, source: str) -> None:
        self.source = source
        self.where = where
        if not isinstance(data, dict):
            raise ProblemFileError(f"{source}: {where} must be a table, got {_tname(data)}")
        self.data = data
        self.used: set[str] = set()
        self.known: set[str] = set()  # optional keys asked about but not read: allowed too

    def error(self, key: str | None, msg: str) -> ProblemFileError:
        loc = f"{self.where} key '{key}'" if key else self.where
        return ProblemFileError(f"{self.source}: {loc}: {msg}")

    def has(self, key: str) -> bool:
        """Is ``key`` given? (No side effect: also used for keys about to be refused.)"""
        return key in self.data

    def optional(self, key: str) -> bool:
        """:meth:`has` for a valid optional key: it is named among the allowed keys even
        where this file does not give it."""
        self.known.add(key)
        return key in self.data

    def get(
        self,
        key: str,
        kind: str,
        default: Any = _REQUIRED,
        *,
        check: Callable[[Any], str | None] | None = None,
        choices: tuple[str, ...] | None = None,
        length: int | None = None,
    ) -> Any:
        self.used.add(key)
        if key not in self.data:
            if default is _REQUIRED:
                raise self.error(key, f"missing required key (expected {_KIND_TEXT[kind]})")
            return default
        value = self.data[key]
        value = _convert(value, kind, lambda m: self.error(key, m))
        if choices is not None and value not in choices:
            raise self.error(key, f"must be one of {', '.join(repr(c) for c in choices)}; got {value!r}")
        if length is not None and len(value) != length:
            raise self.error(key, f"must have {length} entries, got {len(value)}")
        if check is not None:
            msg = check(value)
            if msg:
                raise self.error(key, f"{msg} (got {value!r})")
        return value

    def table(self, key: str, where: str | None = None) -> "_Table":
        self.used.add(key)
        return _Table(self.data.get(key, {}), where or f"[{key}]", self.source)

    def finish(self) -> None:
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            allowed = ", ".join(sorted(self.used | self.known)) or "none"
            raise self.error(unknown[0], f"unknown key; allowed keys here: {allowed}")


_KIND_TEXT = {
    "float": "a number",
    "int": "an integer",
    "str": "a string",
    "bool": "true or false",
    "floats": "a list of numbers",
    "strs": "a list of strings",
    "tables": "an array of tables",
}


def _tname(v: Any) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
            list: "a list", dict: "a table"}.get(type(v), type(v).__name__)


def _convert(value: Any, kind: str, err: Callable[[str], ProblemFileError]) -> Any:
    def num(v: Any) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise err(f"expected {_KIND_TEXT[kind]}, got {_tname(v)} {v!r}")
        if not math.isfinite(v):
            raise err(f"must be finite, got {v!r}")
        return float(v)

    if kind == "float":
        return num(value)
    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise err(f"expected an integer, got {_tname(value)} {value!r}")
        return value
    if kind == "str":
        if not isinstance(value, str):
            raise err(f"expected a string, got {_tname(value)} {value!r}")
        return value
    if kind == "bool":
        if not isinstance(value, bool):
            raise err(f"expected true or false, got {_tname(value)} {value!r}")
        return value
    if kind == "floats":
        if not isinstance(value, list):
            raise err(f"expected a list of numbers, got {_tname(value)} {value!r}")
        return tuple(num(v) for v in value)
    if kind == "strs":
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise err(f"expected a list of strings, got {value!r}")
        return tuple(value)
    if kind == "tables":
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise err("expected an array of tables ([[...]])")
        return value
    raise AssertionError(kind)  # pragma: no cover - programming error


def _positive(v: float) -> str | None:
    return None if v > 0 else "must be > 0"


def _nonnegative(v: float) -> str | None:
    return None if v >= 0 else "must be >= 0"


# ---------------------------------------------------------------------------------------
# sections
# ---------------------------------------------------------------------------------------
def _parse_limits(tab: _Table) -> tuple[Limits, float | None]:
    fy = tab.get("yield_force_n", "float", None, check=_positive)
    delta = tab.get("delta", "float", 1.0, check=lambda v: None if 0 < v <= 1 else "must lie in (0, 1]")
    alloc = tab.get("allocation", "str", "inf", choices=ALLOCATIONS)
    tmin = tab.get("min_tension_n", "float", None, check=_nonnegative)
    tab.finish()
    return Limits(delta=delta, allocation=alloc, min_tension_n=tmin), fy


def _min_tension_message(limits: Limits, model: TendonModel) -> str | None:
    """Why ``limits.min_tension_n`` leaves some tendon no tension range (None if it does not).

    The upper limit of tendon i is ``(1 + δ) f_y,i/2``; a lower bound at or above it leaves
    no admissible tension (unchecked, the allocation later failed with "yield_force must be
    > 0", naming neither file nor key). Per-tendon yield forces can differ, so the check
    needs the model.
    """
    tmin = limits.min_tension_n
    if tmin is None or model.m == 0:
        return None
    upper = (1.0 + limits.delta) * model.yield_forces / 2.0
    bad = np.flatnonzero(tmin >= upper)
    if bad.size == 0:
        return None
    more = f" and {bad.size - _LIST_AT_MOST} more" if bad.size > _LIST_AT_MOST else ""
    if np.all(upper[bad] == upper[bad[0]]):
        names = ", ".join(f"'{model.tendon_names[i]}'" for i in bad[:_LIST_AT_MOST])
        which = f"{names}{more} ({upper[bad[0]]:.6g} N)"
    else:
        which = ", ".join(f"'{model.tendon_names[i]}' ({upper[i]:.6g} N)" for i in bad[:_LIST_AT_MOST]) + more
    return (f"[limits] key 'min_tension_n': must be below the upper tension limit (1 + delta) f_y/2 "
            f"(delta = {limits.delta:g}) of every tendon (got {tmin!r}); no tension range is left "
            f"for tendon(s) {which}")


def _parse_methods(tab: _Table) -> tuple[str, ...]:
    """``[solver] methods``: names from :data:`tens_ocp.mintime.METHODS` (empty: all)."""
    from .mintime import METHODS  # here: tens_ocp.mintime imports this module

    methods = tab.get("methods", "strs", ())
    unknown = [m for m in methods if m not in METHODS]
    if unknown:
        plural = "s" if len(unknown) > 1 else ""
        raise tab.error("methods", f"unknown method{plural} {', '.join(map(repr, unknown))}; "
                        f"methods: {', '.join(METHODS)}")
    twice = sorted({m for m in methods if methods.count(m) > 1})
    if twice:
        raise tab.error("methods", f"lists {', '.join(map(repr, twice))} more than once")
    return methods


def _parse_family(tab: _Table, family: str, yield_force: float | None) -> ModelSpec:
    fam = FAMILIES[family]
    ptab = tab.table("parameters", "[model.parameters]")
    kwargs: dict[str, Any] = {}
    for pname, (default, _doc) in fam.parameters.items():
        if isinstance(default, bool):
            kind = "bool"
        elif isinstance(default, int):
            kind = "int"
        elif isinstance(default, str):
            kind = "str"
        else:
            kind = "float"
        check = _positive if kind in ("int", "float") else None
        val = ptab.get(pname, kind, default, check=check)
        kwargs[pname] = val
    ptab.finish()
    tab.finish()
    if yield_force is None:
        raise ProblemFileError(f"{tab.source}: [limits] key 'yield_force_n': missing required key (a number)")
    try:
        return fam.build(yield_force_n=yield_force, **kwargs)
    except ModelError as exc:
        raise ProblemFileError(f"{tab.source}: [model.parameters]: {exc}") from None


def _parse_generic(tab: _Table, yield_force: float | None) -> ModelSpec:
    dim = tab.get("dimension", "int", check=lambda v: None if v in (2, 3) else "must be 2 or 3")
    grav = tab.get("gravity_m_per_s2", "floats", tuple([0.0] * dim), length=dim)
    anchors = []
    for i, raw in enumerate(tab.get("anchors", "tables", [])):
        at = _Table(raw, f"[[model.anchors]] #{i + 1}", tab.source)
        name = at.get("name", "str")
        at.where += f" '{name}'"
        pos = at.get("position_m", "floats", length=dim)
        at.finish()
        anchors.append(_built(at, Anchor, name, pos))
    bars = []
    raw_bars = tab.get("bars", "tables")
    for i, raw in enumerate(raw_bars):
        bt = _Table(raw, f"[[model.bars]] #{i + 1}", tab.source)
        name = bt.get("name", "str")
        bt.where += f" '{name}'"
        kind = bt.get("kind", "str", "serial", choices=("serial", "free"))
        length = bt.get("length_m", "float", check=_positive)
        mass = bt.get("mass_kg", "float", check=_positive)
        base = bt.get("base", "str", None)
        if kind == "serial" and base is None:
            raise bt.error("base", "missing required key: a serial bar needs the node its base sits on")
        if kind == "free" and base is not None:
            raise bt.error("base", "a free bar has no base (its centre position is a coordinate)")
        bt.finish()
        bars.append(_built(bt, Bar, name, kind, length, mass, base))
    tendons = []
    for i, raw in enumerate(tab.get("tendons", "tables")):
        tt = _Table(raw, f"[[model.tendons]] #{i + 1}", tab.source)
        name = tt.get("name", "str")
        tt.where += f" '{name}'"
        kind = tt.get("kind", "str", "cable", choices=("cable", "joint"))
        fy = tt.get("yield_force_n", "float", yield_force, check=_positive)
        if fy is None:
            raise tt.error("yield_force_n", "missing: give it here or as [limits] yield_force_n")
        k = tt.get("stiffness_n_per_m", "float", 1.0e4, check=_positive)
        if kind == "cable":
            t = _built(tt, Tendon, name, "cable", fy, k, from_node=tt.get("from", "str"), to_node=tt.get("to", "str"))
        else:
            t = _built(
                tt, Tendon, name, "joint", fy, k,
                bar=tt.get("bar", "str"),
                angle=tt.get("angle", "str", "theta", choices=("theta", "phi")),
                radius_m=tt.get("radius_m", "float", check=_positive),
                sign=tt.get("sign", "int", 1, check=lambda v: None if v in (1, -1) else "must be 1 or -1"),
                relative_to=tt.get("relative_to", "str", None),
                length_at_zero_m=tt.get("length_at_zero_m", "float", 1.0),
            )
        tt.finish()
        tendons.append(t)
    tab.finish()
    try:
        return ModelSpec(dim, grav, tuple(anchors), tuple(bars), tuple(tendons))
    except ModelError as exc:
        raise ProblemFileError(f"{tab.source}: [model]: {exc}") from None


def _built(table: _Table, cls: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """``cls(*args, **kwargs)`` (a model part that checks itself), its ModelError turned into
    a ProblemFileError naming the file and the table entry."""
    try:
        return cls(*args, **kwargs)
    except ModelError as exc:
        raise ProblemFileError(f"{table.source}: {table.where}: {exc}") from None


def _parse_model(tab: _Table, yield_force: float | None) -> tuple[ModelSpec, str | None]:
    family = tab.get("family", "str", None)
    if family is not None:
        if family not in FAMILIES:
            raise tab.error(
                "family", f"unknown family {family!r}; families: {', '.join(sorted(FAMILIES))} "
                "(or omit 'family' and describe anchors, bars and tendons)"
            )
        generic = [k for k in ("dimension", "gravity_m_per_s2", "anchors", "bars", "tendons") if tab.has(k)]
        if generic:
            raise tab.error(generic[0], f"not allowed together with family = {family!r}")
        return _parse_family(tab, family, yield_force), family
    if tab.has("parameters"):
        raise tab.error("parameters", "only allowed with a 'family'")
    return _parse_generic(tab, yield_force), None


def _coordinates(tab: _Table, prefix: str, model: TendonModel) -> np.ndarray:
    """Read ``{prefix}_deg`` (angles, degrees) and ``{prefix}_m`` (positions, metres)."""
    mask = model.angle_mask
    n_ang, n_len = int(mask.sum()), int((~mask).sum())
    ang_names = [nm for nm, a in zip(model.coordinate_names, mask) if a]
    len_names = [nm for nm, a in zip(model.coordinate_names, mask) if not a]
    q = np.zeros(model.n)
    deg = tab.get(f"{prefix}_deg", "floats", _REQUIRED if n_ang else None)
    if deg is not None:
        if len(deg) != n_ang:
            raise tab.error(f"{prefix}_deg", f"must list {n_ang} angles in degrees, one per angle "
                            f"coordinate ({', '.join(ang_names)}); got {len(deg)}")
        q[mask] = np.radians(deg)
    if n_len:
        pos = tab.get(f"{prefix}_m", "floats")
        if len(pos) != n_len:
            raise tab.error(f"{prefix}_m", f"must list {n_len} positions in metres "
                            f"({', '.join(len_names)}); got {len(pos)}")
        q[~mask] = pos
    elif tab.has(f"{prefix}_m"):
        raise tab.error(f"{prefix}_m", "this model has no position coordinates (only angles)")
    return q


def _waypoint_rows(tab: _Table, key: str, width: int, names: list[str], unit: str) -> list[tuple[float, ...]]:
    """Read ``key`` as a list of waypoints, each a list of ``width`` numbers."""
    tab.used.add(key)
    raw = tab.data.get(key)
    if not isinstance(raw, list) or not raw or not all(isinstance(r, list) for r in raw):
        raise tab.error(key, f"expected a list of waypoints, each a list of {width} numbers in {unit} "
                        f"({', '.join(names)}), got {_tname(raw)} {raw!r}")
    rows = []
    for k, row in enumerate(raw):
        vals = _convert(row, "floats", lambda msg, k=k: tab.error(key, f"waypoint #{k + 1}: {msg}"))
        if len(vals) != width:
            raise tab.error(key, f"waypoint #{k + 1} has {len(vals)} values, expected {width} in {unit}, "
                            f"one per coordinate ({', '.join(names)})")
        rows.append(vals)
    return rows


def _parse_joint_spline(tab: _Table, model: TendonModel) -> PathSpec:
    """``[path] kind = "joint-spline"``: waypoints in degrees/metres, knots, end condition."""
    mask = model.angle_mask
    n_ang, n_len = int(mask.sum()), int((~mask).sum())
    ang_names = [nm for nm, a in zip(model.coordinate_names, mask) if a]
    len_names = [nm for nm, a in zip(model.coordinate_names, mask) if not a]
    blocks: dict[str, list[tuple[float, ...]]] = {}
    for key, width, names, unit in (("waypoints_deg", n_ang, ang_names, "degrees"),
                                    ("waypoints_m", n_len, len_names, "metres")):
        if width:
            if not tab.has(key):
                raise tab.error(key, f"missing required key (expected a list of waypoints, each a list of "
                                f"{width} numbers in {unit}: {', '.join(names)})")
            blocks[key] = _waypoint_rows(tab, key, width, names, unit)
        elif tab.has(key):
            raise tab.error(key, f"this model has no {'angle' if key.endswith('deg') else 'position'} coordinates")
    counts = {k: len(v) for k, v in blocks.items()}
    if len(set(counts.values())) > 1:
        raise tab.error("waypoints_m", f"must list as many waypoints as 'waypoints_deg' "
                        f"({counts['waypoints_deg']}), got {counts['waypoints_m']}")
    K1 = next(iter(counts.values()))
    first = next(iter(blocks))
    if K1 < 2:
        raise tab.error(first, f"a spline needs at least 2 waypoints, got {K1}")
    Q = np.zeros((K1, model.n))
    if n_ang:
        Q[:, mask] = np.radians(np.array(blocks["waypoints_deg"]))
    if n_len:
        Q[:, ~mask] = np.array(blocks["waypoints_m"])
    for k in range(K1 - 1):
        if np.array_equal(Q[k], Q[k + 1]):
            raise tab.error(first, f"waypoints #{k + 1} and #{k + 2} are the same configuration "
                            "(zero-length segment); remove the repeated waypoint")
    knots: str | tuple[float, ...]
    if tab.optional("waypoint_s") and tab.optional("knots"):
        raise tab.error("knots", "give either 'knots' (a rule) or 'waypoint_s' (explicit knots), not both")
    if tab.has("waypoint_s"):
        knots = tab.get("waypoint_s", "floats")
        if len(knots) != K1:
            raise tab.error("waypoint_s", f"must list {K1} knots, one per waypoint; got {len(knots)}")
        if knots[0] != 0.0 or knots[-1] != 1.0:
            raise tab.error("waypoint_s", f"must start at 0 and end at 1 (got {list(knots)})")
        if any(b <= a for a, b in zip(knots, knots[1:])):
            raise tab.error("waypoint_s", f"must be strictly increasing (got {list(knots)})")
    else:
        knots = tab.get("knots", "str", "uniform", choices=KNOT_RULES)
    end = tab.get("end_condition", "str", "natural", choices=END_CONDITIONS)
    tab.finish()
    return PathSpec("joint-spline", {"waypoints": Q, "knots": knots, "end_condition": end})


_TUBE_BAR_RE = re.compile(r"^c(?P<cell>[1-9][0-9]*)s(?P<stage>[1-9][0-9]*)$")


def _parse_helix_tube(tab: _Table, model: TendonModel) -> PathSpec:
    """``[path] kind = "helix-tube"``: the seed's helix tube (§5) and the model's bars."""
    def at_least_one(v: int) -> str | None:
        return None if v >= 1 else "must be >= 1"

    cells = tab.get("cells", "int", check=at_least_one)
    stages = tab.get("stages", "int", check=at_least_one)
    a = tab.get("helix_radius_m", "float", check=_positive)
    pitch = tab.get("helix_pitch_m", "float")
    gamma = tab.get("tube_radius_m", "float", check=_positive)
    arclength_msg = "must be > 0 (at arclength 0 every chord has zero length)"
    s0 = tab.get("start_arclength_m", "float", check=lambda v: None if v > 0 else arclength_msg)
    s1 = tab.get("end_arclength_m", "float", check=lambda v: None if v > 0 else arclength_msg)
    tab.finish()
    if s0 == s1:
        raise tab.error("end_arclength_m", f"equals 'start_arclength_m' ({s0}): zero-length path")
    b = pitch / (2.0 * math.pi)
    rc = (a * a + b * b) / a
    if not gamma < rc:
        raise tab.error("tube_radius_m", f"must be smaller than the helix's radius of curvature "
                        f"(a^2 + b^2)/a = {rc!r} m, b = pitch/(2 pi) (got {gamma!r})")
    if model.dimension != 3:
        raise tab.error("kind", f"'helix-tube' drives 3-D serial bars; the model is {model.dimension}-D")
    bars = {bar.name: bar for bar in model.spec.bars}
    needed = [f"c{i}s{j}" for i in range(1, cells + 1) for j in range(1, stages + 1)]
    missing = [nm for nm in needed if nm not in bars]
    if missing:
        raise tab.error(None, f"cells = {cells}, stages = {stages} need bars c{{cell}}s{{stage}}; the model has "
                        f"no bar {', '.join(map(repr, missing))} (bars: {', '.join(bars)})")
    extra = [nm for nm in bars if nm not in needed]
    if extra:
        raise tab.error(None, f"the path gives {2 * len(needed)} coordinates (cells x stages x 2), the model "
                        f"has {model.n}: bar(s) {', '.join(map(repr, extra))} are not on the tube")
    tube_start = {}
    try:
        tube = Tube(helix_curve(a, pitch), gamma)
    except PathError as exc:  # guarded above; kept so that a new check cannot escape
        raise tab.error(None, str(exc)) from None
    anchors = {an.name: np.array(an.position_m) for an in model.spec.anchors}
    for i in range(1, cells + 1):
        tube_start[i] = tube.point(0.0, cell_angle(i, cells))
        for j in range(1, stages + 1):
            bar = bars[f"c{i}s{j}"]
            want = f"c{i}s{j - 1}.tip" if j > 1 else "an anchor"
            if bar.kind != "serial":
                raise tab.error(None, f"bar 'c{i}s{j}' must be a serial bar (its base on {want})")
            if j > 1 and bar.base != f"c{i}s{j - 1}.tip":
                raise tab.error(None, f"bar 'c{i}s{j}' must be based on 'c{i}s{j - 1}.tip' (a cell is a "
                                f"chain), got base {bar.base!r}")
            if j == 1:
                if bar.base not in anchors:
                    raise tab.error(None, f"bar 'c{i}s1' must be based on an anchor at the tube's start "
                                    f"x(0, v_{i}), got base {bar.base!r}")
                # problem files and families write anchor positions to >= 7 significant
                # digits; a larger mismatch means different helix or tube parameters
                if np.linalg.norm(anchors[bar.base] - tube_start[i]) > 1e-6:
                    where = ", ".join(f"{x:.6g}" for x in tube_start[i])
                    got = ", ".join(f"{x:.6g}" for x in anchors[bar.base])
                    raise tab.error(None, f"bar 'c{i}s1' is based at anchor {bar.base!r} ({got}) but the tube "
                                    f"starts at ({where}) for cell {i}; give the same helix and tube "
                                    "radius and pitch as the model")
    order = []
    for nm in model.bar_names:
        mt = _TUBE_BAR_RE.match(nm)
        if mt is None:  # pragma: no cover - every bar name was checked against `needed`
            raise tab.error(None, f"bar {nm!r} is not named c{{cell}}s{{stage}}")
        order.append((int(mt.group("cell")), int(mt.group("stage"))))
    params = {
        "helix_radius_m": a, "helix_pitch_m": pitch, "tube_radius_m": gamma, "cells": cells,
        "stages": stages, "arclength_start_m": s0, "arclength_end_m": s1, "bar_order": tuple(order),
    }
    return PathSpec("helix-tube", params)


def _parse_path(tab: _Table, model: TendonModel) -> tuple[PathSpec, GeometricPath | None]:
    """Validated path spec, and the path itself when validation had to build it."""
    kind = tab.get("kind", "str", choices=PATH_KINDS)
    if kind == "joint-line":
        q0 = _coordinates(tab, "start", model)
        q1 = _coordinates(tab, "end", model)
        tab.finish()
        if np.allclose(q0, q1):
            raise tab.error(None, "start and end are the same configuration (zero-length path)")
        return PathSpec(kind, {"start": q0, "end": q1}), None
    if kind == "joint-spline":
        spec = _parse_joint_spline(tab, model)
    elif kind == "helix-tube":
        spec = _parse_helix_tube(tab, model)
    else:  # pragma: no cover - guarded by choices
        raise AssertionError(kind)
    try:  # the numerical checks of the path itself (e.g. a chord turning vertical)
        built = build_path(spec)
    except PathError as exc:
        raise tab.error(None, str(exc)) from None
    return spec, built


def _shortest_cable(model: TendonModel, path: GeometricPath) -> str | None:
    """Message for the first cable whose ends coincide somewhere on the path (None if none).

    A cable of length ℓ < ``MIN_CABLE_LENGTH_M`` has no direction ``(p_to − p_from)/ℓ``,
    so G (and every solver) gets 0/0 there. The lengths are evaluated on
    ``CABLE_SAMPLES`` uniform values of s (one mapped evaluation of the path and one of the
    model's ``lengths``). The sampled minima of ℓ² that may hide a zero between samples
    (a cable whose ends pass through each other has ℓ ≈ v |s − s*|) are refined on the
    continuous path by :func:`tens_ocp.dips.refined_zeros`, on ℓ² (smooth where ℓ has a
    kink).
    """
    cables = np.asarray(model.cable_indices, dtype=int)
    if cables.size == 0:
        return None
    s = np.linspace(0.0, 1.0, CABLE_SAMPLES)
    Q = path.evaluate(s)[0]
    L = map_eval(model.lengths, Q)[0][:, cables, 0]  # (samples, cables)

    def length_at(si: float, i: int) -> float:
        """Length of tendon ``i`` at ``s = si`` on the continuous path (two direct calls)."""
        q = np.asarray(path.function(si)[0], float).ravel()
        return float(np.asarray(model.lengths(q))[i, 0])

    found: list[tuple[int, float, float]] = []  # (tendon index, s, length)
    for j, i in enumerate(int(c) for c in cables):
        # ℓ² is smooth where ℓ has a kink (ends passing through each other): refined on it
        zeros = refined_zeros(s, L[:, j] ** 2, lambda x, i=i: length_at(x, i) ** 2, MIN_CABLE_LENGTH_M ** 2)
        if zeros:
            found.append((i, zeros[0][0], float(np.sqrt(zeros[0][1]))))
    if not found:
        return None
    i, sk, lk = found[0]
    q = np.asarray(path.function(sk)[0], float).ravel()
    config = ", ".join(
        f"{nm} = {np.degrees(v):.6g} deg" if unit == "rad" else f"{nm} = {v:.6g} m"
        for nm, unit, v in zip(model.coordinate_names, model.coordinate_units, q))
    also = [model.tendon_names[t] for t, _, _ in found[1:]]
    also_txt = f" (also {', '.join(map(repr, also))})" if also else ""
    return (f"[model] tendon '{model.tendon_names[i]}': its ends coincide at s = {sk:.6g} "
            f"(length {lk:.3g} m; configuration {config}): the cable direction and G are "
            f"undefined there{also_txt}")


def _numbers(table: dict[str, Any], dotted: str, shown: str) -> Iterator[tuple[str, float]]:
    """Every number of a parsed TOML ``table`` with where it is, in the form the errors
    use (``[model.parameters] key 'mass_kg'``, ``[[model.bars]] #1 'upper' key 'mass_kg'``);
    lists (also of lists) give one entry per number."""
    def flat(v: Any) -> Iterator[float]:
        if isinstance(v, list):
            for x in v:
                yield from flat(x)
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            yield float(v)

    for key, value in table.items():
        if isinstance(value, dict):
            yield from _numbers(value, f"{dotted}.{key}", f"[{dotted}.{key}]")
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            for i, entry in enumerate(value):
                name = entry.get("name")
                label = f"[[{dotted}.{key}]] #{i + 1}" + (f" '{name}'" if isinstance(name, str) else "")
                yield from _numbers(entry, f"{dotted}.{key}", label)
        else:
            for x in flat(value):
                yield f"{shown} key '{key}'", x


def _too_large(data: dict[str, Any], source: str, tables: tuple[str, ...], what: str) -> ProblemFileError:
    """The error for a derived quantity that overflows, ``what`` saying how (e.g. ``"makes
    v2 not finite at s = 0"``): it names the number of largest magnitude among the
    top-level ``tables`` the quantity depends on (overflow needs a large factor; moderate
    values cannot reach :data:`REPRESENTABLE`)."""
    found = [x for t in tables if isinstance(data.get(t), dict) for x in _numbers(data[t], t, f"[{t}]")]
    if not found:  # pragma: no cover - every derived quantity depends on some number
        return ProblemFileError(f"{source}: {what}")
    where, value = max(found, key=lambda x: abs(x[1]))
    return ProblemFileError(
        f"{source}: {where}: {value:.6g} is too large: it {what} (every quantity derived from the file must "
        f"stay within ±{REPRESENTABLE:.0e}, so that products and squares of them are finite in double "
        "precision; this is the largest of the values that quantity depends on)")


def _state(x: np.ndarray) -> tuple[int, str] | None:
    """``(sample, "not finite" | "reach …")`` for the first sample (rows of ``x``) beyond
    :data:`REPRESENTABLE`, or None."""
    with np.errstate(invalid="ignore"):
        bad = ~np.all(np.abs(x.reshape(x.shape[0], -1)) <= REPRESENTABLE, axis=1)
    if not bad.any():
        return None
    k = int(np.argmax(bad))
    row = x[k].ravel()
    finite = np.all(np.isfinite(row))
    return k, "not finite" if not finite else f"reach {float(np.max(np.abs(row))):.3g}"


def _derived_dynamics(data: dict[str, Any], source: str, model: TendonModel, path: GeometricPath,
                      limits: Limits) -> PathDynamics:
    """The path dynamics of a parsed problem, with every quantity derived from it checked
    against :data:`REPRESENTABLE` on :data:`CABLE_SAMPLES` samples of s.

    Raises
    ------
    ProblemFileError
        Naming the file value that makes a derived quantity overflow (:func:`_too_large`).
    """
    dyn = PathDynamics(model, path)
    s = np.linspace(0.0, 1.0, CABLE_SAMPLES)
    with np.errstate(over="ignore", invalid="ignore"):
        g = dyn.evaluate(s)
        upper = (1.0 + limits.delta) * (model.yield_forces / 2.0)
        absG = np.abs(g.G)
        checks = (
            ("the path q(s), q′(s), q″(s)", np.concatenate([g.q, g.dq, g.ddq], axis=1), ("path",)),
            ("the tendon coupling G", g.G, ("model", "path")),
            ("the path dynamics' inertia terms u = M q′, v₂ = M q″ + V q′",
             np.concatenate([g.u, g.v2], axis=1), ("model", "path")),
            ("the path dynamics' gravity term v₀", g.v0, ("model", "path")),
            ("the tendons' largest generalized force |G| (1 + δ) f_y/2", absG @ upper,
             ("model", "limits", "path")),
            ("the tendons' stiffness term G k Gᵀ", (absG ** 2) @ model.stiffness, ("model", "path")),
        )
        for what, x, tables in checks:
            bad = _state(x)
            if bad is not None:
                raise _too_large(data, source, tables, f"makes {what} {bad[1]} at s = {s[bad[0]]:.6g}")
    return dyn


def _check_boundary(data: dict[str, Any], source: str, dyn: PathDynamics, boundary: Boundary) -> None:
    """The boundary path speeds² and their velocity forces ``v2 ṡ²`` within
    :data:`REPRESENTABLE` (a speed of 1e200 1/s overflows ṡ²)."""
    for s, v, label in ((0.0, boundary.start_speed_per_s, "start"), (1.0, boundary.end_speed_per_s, "end")):
        with np.errstate(over="ignore", invalid="ignore"):
            b = np.float64(v) * np.float64(v)
            force = np.append(dyn.at(s)[1] * b, b)[None, :]
        bad = _state(force)
        if bad is not None:
            raise _too_large(data, source, ("boundary", "model", "path"),
                             f"makes the {label} speed ṡ² or its velocity force v₂ ṡ² {bad[1]}")


def build_path(spec: PathSpec) -> GeometricPath:
    """Build the :class:`GeometricPath` of a validated :class:`PathSpec`."""
    p = spec.params
    if spec.kind == "joint-line":
        return joint_line(p["start"], p["end"])
    if spec.kind == "joint-spline":
        return joint_spline(p["waypoints"], p["knots"], p["end_condition"])
    if spec.kind == "helix-tube":
        return helix_tube_path(**p)
    raise PathError(f"unknown path kind {spec.kind!r}; kinds: {', '.join(PATH_KINDS)}")


# ---------------------------------------------------------------------------------------
# entry points
# ---------------------------------------------------------------------------------------
def problem_from_dict(data: dict[str, Any], name: str = "problem", source: str = "<dict>") -> Problem:
    """Validate a problem given as a dictionary (the parsed TOML) and build it.

    Raises
    ------
    ProblemFileError
        With a one-line message naming ``source``, the table, the key and what is allowed.
    """
    top = _Table(data, "top level", source)
    description = top.get("description", "str", "")
    for required in ("model", "path"):
        if required not in data:
            raise top.error(required, f"missing required table [{required}]")
    limits, fy = _parse_limits(top.table("limits"))
    try:  # Python's float power raises on overflow (e.g. m a² of a bar 1e200 m long)
        spec, family = _parse_model(top.table("model"), fy)
        model = TendonModel(spec)
    except OverflowError:
        raise _too_large(data, source, ("model",), "makes the model's inertia overflow") from None
    msg = _min_tension_message(limits, model)
    if msg:
        raise ProblemFileError(f"{source}: {msg}")
    try:
        path_spec, built_path = _parse_path(top.table("path"), model)
        if built_path is None:
            built_path = build_path(path_spec)
    except OverflowError:
        raise _too_large(data, source, ("path",), "makes the path overflow") from None
    short = _shortest_cable(model, built_path)
    if short is not None:
        raise ProblemFileError(f"{source}: {short}")
    dyn = _derived_dynamics(data, source, model, built_path, limits)
    bt = top.table("boundary")
    boundary = Boundary(
        bt.get("start_speed_per_s", "float", 0.0, check=_nonnegative),
        bt.get("end_speed_per_s", "float", 0.0, check=_nonnegative),
    )
    bt.finish()
    _check_boundary(data, source, dyn, boundary)
    st = top.table("solver")
    solver = SolverDefaults(
        grid=st.get("grid", "int", 1000, check=lambda v: None if v >= MIN_GRID else f"must be >= {MIN_GRID}"),
        methods=_parse_methods(st),
    )
    st.finish()
    top.finish()
    prob = Problem(name, description, source, spec, family, limits, path_spec, boundary, solver)
    prob.__dict__["model"] = model  # reuse the model, path and path dynamics built for validation
    prob.__dict__["path"] = built_path
    prob.__dict__["_cache"] = {"dynamics": dyn}  # the key of tens_ocp.mintime.common.path_dynamics
    return prob


def problem_dirs() -> list[Path]:
    """Folders searched for named problems, in order.

    ``$TENS_OCP_PROBLEMS`` (``os.pathsep``-separated), ``./problems`` in the working
    directory, then the problems shipped with the package.
    """
    dirs = [Path(p) for p in os.environ.get("TENS_OCP_PROBLEMS", "").split(os.pathsep) if p]
    dirs.append(Path.cwd() / "problems")
    try:
        dirs.append(Path(str(resources.files("tens_ocp.problems"))))
    except ModuleNotFoundError:  # pragma: no cover - broken install
        pass
    seen: list[Path] = []
    for d in dirs:
        if d.is_dir() and d.resolve() not in [s.resolve() for s in seen]:
            seen.append(d)
    return seen


def list_problems() -> dict[str, Path]:
    """Named problems: name -> file, first folder of :func:`problem_dirs` winning."""
    found: dict[str, Path] = {}
    for d in problem_dirs():
        for f in sorted(d.glob("*.toml")):
            found.setdefault(f.stem, f)
    return dict(sorted(found.items()))


def load_problem(name_or_path: str | os.PathLike[str]) -> Problem:
    """Load a named problem (see :func:`list_problems`) or any TOML problem file.

    Raises
    ------
    ProblemFileError
        If the name is unknown, the file cannot be read or parsed, or a key is invalid.
    """
    text = os.fspath(name_or_path)
    path = Path(text)
    if not (path.suffix == ".toml" or os.sep in text or path.is_file()):
        named = list_problems()
        if text not in named:
            raise ProblemFileError(
                f"unknown problem {text!r}; named problems: {', '.join(named) or 'none'} "
                "(or give the path of a .toml file)"
            )
        path = named[text]
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ProblemFileError(f"{path}: cannot read problem file ({exc.strerror})") from None
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ProblemFileError(f"{path}: not valid TOML: {exc}") from None
    return problem_from_dict(data, name=path.stem, source=str(path))
