"""Progress bars that show on a terminal and stay quiet otherwise (or when asked)."""

from __future__ import annotations

import sys
from collections.abc import Iterable, Iterator
from typing import TypeVar

from tqdm import tqdm

T = TypeVar("T")


def progress(
    items: Iterable[T], *, desc: str, quiet: bool = False, total: int | None = None
) -> Iterator[T]:
    """Wrap ``items`` in a tqdm bar on stderr when it is a terminal and not ``quiet``."""
    disable = quiet or not sys.stderr.isatty()
    return iter(tqdm(items, desc=desc, total=total, disable=disable, leave=False))
