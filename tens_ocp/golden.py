"""Golden minimum times: ``results/mintimes.json``, regenerated on purpose only.

``tens-ocp compare --all --update-golden`` solves every named problem with every method
and both allocations and writes the file; the tests re-solve and compare, so a change
in a minimum time fails until the file is regenerated deliberately.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Iterable

__all__ = ["GOLDEN_FILE", "load_golden", "write_golden", "golden_key"]

GOLDEN_FILE = Path("results") / "mintimes.json"
COMMAND = "tens-ocp compare --all --update-golden"


def golden_key(problem: str, method: str, allocation: str) -> str:
    return f"{problem}|{method}|{allocation}"


def load_golden(path: Path | str = GOLDEN_FILE) -> dict[str, dict[str, Any]]:
    """Entries by :func:`golden_key`; empty if the file does not exist."""
    p = Path(path)
    if not p.is_file():
        return {}
    data = json.loads(p.read_text())
    return {golden_key(e["problem"], e["method"], e["allocation"]): e for e in data["entries"]}


def write_golden(entries: Iterable[dict[str, Any]], path: Path | str = GOLDEN_FILE) -> Path:
    """Merge ``entries`` into the file.

    Each entry: ``problem``, ``method``, ``allocation``, ``grid`` (points of the solution's
    grid), ``grid_option`` (the ``grid`` option it was solved with; None = the method's
    default, e.g. 100 intervals for collocation), ``status`` and ``T`` (seconds or None).
    """
    p = Path(path)
    current = load_golden(p)
    for e in entries:
        current[golden_key(e["problem"], e["method"], e["allocation"])] = e
    rows = [current[k] for k in sorted(current)]
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(json.dumps({"generated_by": COMMAND, "entries": rows}, indent=2) + "\n")
    return p
