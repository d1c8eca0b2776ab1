"""Progress bars for long runs: tqdm on stderr when wanted, the plain items otherwise."""

from __future__ import annotations

import sys
from typing import Iterable, TypeVar

__all__ = ["progress"]

T = TypeVar("T")


def progress(items: Iterable[T], desc: str, enabled: bool = True) -> Iterable[T]:
    """``items`` wrapped in a tqdm bar on stderr (``enabled``, tqdm installed and stderr a
    terminal: a bar redrawn into a log file or a pipe is only noise)."""
    if not enabled:
        return items
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is a dependency
        return items
    return tqdm(items, desc=desc, file=sys.stderr, leave=False, disable=None)  # None: off if not a tty
