"""Exceptions raised by tens_ocp.

Every exception derives from :class:`TensOcpError` and from the built-in exception that
matches its meaning, so ``except ValueError`` keeps working for callers that do not know
this package.
"""

from __future__ import annotations

__all__ = [
    "TensOcpError",
    "ProblemFileError",
    "ModelError",
    "PathError",
    "InfeasibleError",
    "SolverError",
    "OptionError",
]


class TensOcpError(Exception):
    """Base class of every error raised by tens_ocp."""


class ProblemFileError(TensOcpError, ValueError):
    """A problem file (or problem dictionary) is malformed.

    The message names the file, the key and what is allowed.
    """


class ModelError(TensOcpError, ValueError):
    """A model description is inconsistent (unknown node, cycle of bars, singular network)."""


class PathError(TensOcpError, ValueError):
    """A path is malformed or leaves the model's valid configurations."""


class InfeasibleError(TensOcpError, ValueError):
    """A requested maneuver or allocation has no admissible solution.

    Solvers report infeasibility as a result status; this exception is raised only by
    helpers that have no result object to return.
    """


class SolverError(TensOcpError, RuntimeError):
    """A numerical solver crashed or returned something unusable."""


class OptionError(TensOcpError, ValueError):
    """An option value the computation cannot use (e.g. a digital control period longer
    than the planned run, found once it has started); the command line's own option
    checks raise it too, and it exits with status 2 (a bad option).

    The library's checks of options that can be judged alone raise a plain ``ValueError``
    before any work; the command line turns those into this error as well.
    """
