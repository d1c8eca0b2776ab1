"""Plain-data description of a tendon-driven bar structure.

A :class:`ModelSpec` lists anchors (fixed nodes), bars (uniform slender rods) and tendons.
It carries no CasADi objects; :class:`tens_ocp.model.TendonModel` turns it into symbolic
functions. Problem files and the built-in families both produce a ``ModelSpec``.

Node references
---------------
A tendon end or a serial bar's base names a node with one of

- ``"NAME"``: the anchor ``NAME`` (a fixed point);
- ``"BAR.base"`` / ``"BAR.tip"``: an end of bar ``BAR``;
- ``"BAR@F"``: the point at fraction ``F`` in [0, 1] of the way from base to tip of ``BAR``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Literal

from ..errors import ModelError

__all__ = ["Anchor", "Bar", "Tendon", "ModelSpec", "parse_node_ref", "NodeRef"]

BarKind = Literal["serial", "free"]
TendonKind = Literal["cable", "joint"]

_FRACTION_RE = re.compile(r"^(?P<bar>[^@.]+)@(?P<frac>[-+0-9.eE]+)$")


@dataclass(frozen=True)
class NodeRef:
    """A parsed node reference: an anchor (``bar is None``) or a point on a bar."""

    text: str
    anchor: str | None = None
    bar: str | None = None
    fraction: float = 0.0  # 0 = base, 1 = tip


def parse_node_ref(text: str) -> NodeRef:
    """Parse a node reference string (see the module docstring).

    Raises
    ------
    ModelError
        If the text is not a valid reference or the fraction is outside [0, 1].
    """
    if not isinstance(text, str) or not text.strip():
        raise ModelError(f"node reference must be a non-empty string, got {text!r}")
    text = text.strip()
    m = _FRACTION_RE.match(text)
    if m:
        try:
            frac = float(m.group("frac"))
        except ValueError:
            raise ModelError(f"node reference {text!r}: fraction {m.group('frac')!r} is not a number") from None
        if not 0.0 <= frac <= 1.0:
            raise ModelError(f"node reference {text!r}: fraction must lie in [0, 1], got {frac}")
        return NodeRef(text, bar=m.group("bar"), fraction=frac)
    if "." in text:
        bar, _, end = text.rpartition(".")
        if end == "base":
            return NodeRef(text, bar=bar, fraction=0.0)
        if end == "tip":
            return NodeRef(text, bar=bar, fraction=1.0)
        raise ModelError(
            f"node reference {text!r}: a bar node is 'BAR.base', 'BAR.tip' or 'BAR@FRACTION'"
        )
    return NodeRef(text, anchor=text)


@dataclass(frozen=True)
class Anchor:
    """A fixed node.

    Attributes
    ----------
    name : str
    position_m : tuple of float
        Position in the world frame, length = model dimension.
    """

    name: str
    position_m: tuple[float, ...]


@dataclass(frozen=True)
class Bar:
    """A uniform slender rod (seed §8).

    Attributes
    ----------
    name : str
    kind : {"serial", "free"}
        ``serial``: the base sits on ``base`` (an anchor or a node of another bar); the
        coordinates are the absolute direction angles (θ in 2-D; θ, φ in 3-D).
        ``free``: the coordinates are the centre position followed by the angles.
    length_m, mass_kg : float
        Length ``a`` and mass ``m``; the rod's rotational inertia about its centre is
        ``m a² / 12``, exact for a thin rod.
    base : str or None
        Node reference of the base (serial bars only).
    """

    name: str
    kind: BarKind
    length_m: float
    mass_kg: float
    base: str | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("serial", "free"):
            raise ModelError(f"bar {self.name!r}: kind must be 'serial' or 'free', got {self.kind!r}")
        if not (math.isfinite(self.length_m) and self.length_m > 0):
            raise ModelError(f"bar {self.name!r}: length must be > 0 m, got {self.length_m}")
        if not (math.isfinite(self.mass_kg) and self.mass_kg > 0):
            raise ModelError(f"bar {self.name!r}: mass must be > 0 kg, got {self.mass_kg}")
        if self.kind == "serial" and not self.base:
            raise ModelError(f"bar {self.name!r}: a serial bar needs a 'base' node")
        if self.kind == "free" and self.base is not None:
            raise ModelError(f"bar {self.name!r}: a free bar has no 'base' (its centre is a coordinate)")


@dataclass(frozen=True)
class Tendon:
    """A tendon: a cable between two nodes, or a joint tendon on a pulley.

    Attributes
    ----------
    name : str
    kind : {"cable", "joint"}
    yield_force_n : float
        Yield force f_y (largest admissible tension, seed §2).
    stiffness_n_per_m : float
        Spring constant for Hooke's law ``t = k (ℓ − u)`` (seed eq. 7).
    from_node, to_node : str
        Node references of a cable's ends.
    bar, angle, radius_m, sign, relative_to, length_at_zero_m
        Joint tendons: the tendon wraps a pulley of radius ``radius_m`` on angle ``angle``
        (``"theta"`` or ``"phi"``) of bar ``bar``, measured relative to the same angle of
        bar ``relative_to`` if given. Its length is
        ``length_at_zero_m − sign · radius_m · (angle − angle_rel)`` so that a positive
        tension drives the angle in the direction of ``sign`` (system 1 of the seed's
        Fig. 2: ``G₁ = r [1, −1]`` for two tendons of sign +1 and −1).
    """

    name: str
    kind: TendonKind
    yield_force_n: float
    stiffness_n_per_m: float = 1.0e4
    from_node: str | None = None
    to_node: str | None = None
    bar: str | None = None
    angle: str = "theta"
    radius_m: float = 0.0
    sign: int = 1
    relative_to: str | None = None
    length_at_zero_m: float = 1.0

    def __post_init__(self) -> None:
        if self.kind not in ("cable", "joint"):
            raise ModelError(f"tendon {self.name!r}: kind must be 'cable' or 'joint', got {self.kind!r}")
        if not (math.isfinite(self.yield_force_n) and self.yield_force_n > 0):
            raise ModelError(f"tendon {self.name!r}: yield force must be > 0 N, got {self.yield_force_n}")
        if not (math.isfinite(self.stiffness_n_per_m) and self.stiffness_n_per_m > 0):
            raise ModelError(
                f"tendon {self.name!r}: stiffness must be > 0 N/m, got {self.stiffness_n_per_m}"
            )
        if self.kind == "cable":
            if not self.from_node or not self.to_node:
                raise ModelError(f"tendon {self.name!r}: a cable needs 'from' and 'to' nodes")
            if self.from_node == self.to_node:
                raise ModelError(f"tendon {self.name!r}: 'from' and 'to' are the same node {self.from_node!r}")
        else:
            if not self.bar:
                raise ModelError(f"tendon {self.name!r}: a joint tendon needs a 'bar'")
            if self.angle not in ("theta", "phi"):
                raise ModelError(f"tendon {self.name!r}: angle must be 'theta' or 'phi', got {self.angle!r}")
            if not (math.isfinite(self.radius_m) and self.radius_m > 0):
                raise ModelError(f"tendon {self.name!r}: pulley radius must be > 0 m, got {self.radius_m}")
            if self.sign not in (1, -1):
                raise ModelError(f"tendon {self.name!r}: sign must be +1 or -1, got {self.sign}")


@dataclass(frozen=True)
class ModelSpec:
    """A whole structure: dimension, gravity, anchors, bars and tendons.

    Attributes
    ----------
    dimension : {2, 3}
    gravity_m_per_s2 : tuple of float
        Gravity acceleration vector (length = dimension); zeros for a horizontal plane.
    anchors, bars, tendons : tuple
    """

    dimension: int
    gravity_m_per_s2: tuple[float, ...]
    anchors: tuple[Anchor, ...] = field(default_factory=tuple)
    bars: tuple[Bar, ...] = field(default_factory=tuple)
    tendons: tuple[Tendon, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        if self.dimension not in (2, 3):
            raise ModelError(f"dimension must be 2 or 3, got {self.dimension}")
        if len(self.gravity_m_per_s2) != self.dimension:
            raise ModelError(
                f"gravity has {len(self.gravity_m_per_s2)} components, the model is {self.dimension}-D"
            )
        if not self.bars:
            raise ModelError("a model needs at least one bar")
        if not self.tendons:
            raise ModelError("a model needs at least one tendon")
        seen: dict[str, str] = {}
        for kind, items in (("anchor", self.anchors), ("bar", self.bars), ("tendon", self.tendons)):
            for it in items:
                if it.name in seen:
                    raise ModelError(f"{kind} name {it.name!r} is already used by {_article(seen[it.name])} "
                                     f"{seen[it.name]}")
                if any(c in it.name for c in ".@ "):
                    raise ModelError(f"{kind} name {it.name!r} may not contain '.', '@' or spaces")
                seen[it.name] = kind
        for a in self.anchors:
            if len(a.position_m) != self.dimension:
                raise ModelError(
                    f"anchor {a.name!r}: position has {len(a.position_m)} components, "
                    f"the model is {self.dimension}-D"
                )
        anchors = {a.name for a in self.anchors}
        bars = {b.name: b for b in self.bars}

        def check_ref(text: str, owner: str) -> NodeRef:
            try:
                ref = parse_node_ref(text)
            except ModelError as exc:
                raise ModelError(f"{owner}: {exc}") from None
            if ref.anchor is not None and ref.anchor not in anchors:
                raise ModelError(
                    f"{owner} names unknown node {text!r}; anchors: {sorted(anchors) or 'none'}, "
                    f"bar nodes: 'BAR.base', 'BAR.tip', 'BAR@F' with BAR in {sorted(bars)}"
                )
            if ref.bar is not None and ref.bar not in bars:
                raise ModelError(f"{owner} names unknown bar {ref.bar!r} in {text!r}; bars: {sorted(bars)}")
            return ref

        for b in self.bars:
            if b.kind == "serial":
                ref = check_ref(b.base or "", f"bar {b.name!r} base")
                if ref.bar == b.name:
                    raise ModelError(f"bar {b.name!r}: its base cannot be one of its own nodes")
        # serial bars must form a tree (no cycles through bases)
        for b in self.bars:
            chain = [b.name]
            cur = b
            while cur.kind == "serial":
                ref = parse_node_ref(cur.base or "")
                if ref.bar is None:
                    break
                if ref.bar in chain:
                    raise ModelError(f"serial bars form a cycle: {' -> '.join(chain + [ref.bar])}")
                chain.append(ref.bar)
                cur = bars[ref.bar]
        for t in self.tendons:
            if t.kind == "cable":
                check_ref(t.from_node or "", f"tendon {t.name!r} 'from'")
                check_ref(t.to_node or "", f"tendon {t.name!r} 'to'")
            else:
                for key, name in (("bar", t.bar), ("relative_to", t.relative_to)):
                    if name is not None and name not in bars:
                        raise ModelError(f"tendon {t.name!r} {key!r} names unknown bar {name!r}; bars: {sorted(bars)}")
                if t.relative_to is not None and t.relative_to == t.bar:
                    raise ModelError(f"tendon {t.name!r}: 'relative_to' names its own bar {t.bar!r} (the "
                                     "angle relative to itself is 0: the tendon would act on nothing)")
                if t.angle == "phi" and self.dimension == 2:
                    raise ModelError(f"tendon {t.name!r}: angle 'phi' exists only in 3-D models")

    @property
    def yield_forces_n(self) -> tuple[float, ...]:
        """Yield force of each tendon, in tendon order."""
        return tuple(t.yield_force_n for t in self.tendons)


def _article(word: str) -> str:
    """'a' or 'an' before ``word`` (by its first letter)."""
    return "an" if word[:1].lower() in "aeiou" else "a"
