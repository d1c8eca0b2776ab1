"""Fixtures shared by the whole suite (fixtures rather than importable helpers: the suite
runs with ``--import-mode=importlib``).

- ``problem_file(base, *edits, name="variant")``: a named problem's file (or a problem
  file's path) with text edits ``(old, new)`` applied, written to the test's temporary
  directory; every ``old`` must occur in the text, so an edit that no longer matches the
  shipped file fails loudly instead of testing the unedited problem;
- ``arm_clamped``: two-link-arm on a clamped spline through three equally spaced points of
  its straight path (the same geometric path, zero-inertia ends), loaded once.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import pytest

from tens_ocp.problem import Problem, load_problem

ARM_LINE = 'kind = "joint-line"\nstart_deg = [20.0, 40.0]\nend_deg = [70.0, 120.0]'
ARM_CLAMPED = ('kind = "joint-spline"\nwaypoints_deg = [[20.0, 40.0], [45.0, 80.0], [70.0, 120.0]]\n'
               'end_condition = "clamped"')


def _write_variant(directory: Path, base: str, edits: tuple[tuple[str, str], ...], name: str) -> Path:
    src = Path(load_problem(base).source).read_text()
    for old, new in edits:
        assert old in src, f"{base}: the text to edit is not in the problem file: {old!r}"
        src = src.replace(old, new)
    f = directory / f"{name}.toml"
    f.write_text(src)
    return f


@pytest.fixture
def problem_file(tmp_path) -> Callable[..., Path]:
    """``problem_file(base, *edits, name="variant") -> Path`` (see the module docstring)."""
    def make(base: str, *edits: tuple[str, str], name: str = "variant") -> Path:
        return _write_variant(tmp_path, base, edits, name)

    return make


@pytest.fixture(scope="session")
def arm_clamped(tmp_path_factory) -> Problem:
    """two-link-arm on a clamped spline through 20/40°, 45/80° and 70/120°: each coordinate
    is the same monotone scalar spline, scaled, so the geometric path (and the minimum
    time) is the shipped straight line's, with q′ = 0 (u = 0) at both ends."""
    f = _write_variant(tmp_path_factory.mktemp("clamped"), "two-link-arm", ((ARM_LINE, ARM_CLAMPED),),
                       "arm-clamped")
    return load_problem(str(f))
