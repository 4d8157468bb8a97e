"""Input validation shared by every public function and CLI subcommand.

Every check raises :class:`InputError` (a ``ValueError``) whose message is one
sentence naming the field, the value received and what is allowed. The CLI maps
``InputError`` to exit status 2; anything else is a bug and is not masked.
"""

from __future__ import annotations

import math
from numbers import Integral, Real


class InputError(ValueError):
    """A user-supplied value is out of its allowed range or of the wrong type."""


def _fmt(value: object) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, Integral) and not isinstance(value, bool) and abs(int(value)) > 10**40:
        return f"{float(value):g}" if abs(int(value)) < 10**308 else "an integer beyond 1e308"
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def check_real(
    field: str,
    value: object,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
) -> float:
    """Return ``value`` as a finite float inside the given bounds, or raise InputError.

    ``lo``/``hi`` are inclusive unless ``lo_open``/``hi_open`` is set.
    """
    if isinstance(value, bool) or not isinstance(value, Real):
        raise InputError(f"{field} must be a real number, got {_fmt(value)}.")
    try:
        x = float(value)
    except OverflowError:  # an int beyond the float range
        raise InputError(f"{field} must be finite, got {_fmt(value)}.") from None
    if not math.isfinite(x):
        raise InputError(f"{field} must be finite, got {_fmt(x)}.")
    bad = (lo is not None and (x <= lo if lo_open else x < lo)) or (
        hi is not None and (x >= hi if hi_open else x > hi)
    )
    if bad:
        if hi is None:
            allowed = f"be {'>' if lo_open else '>='} {lo:g}"
        elif lo is None:
            allowed = f"be {'<' if hi_open else '<='} {hi:g}"
        else:
            left = "(" if lo_open else "["
            right = ")" if hi_open else "]"
            allowed = f"lie in {left}{lo:g}, {hi:g}{right}"
        raise InputError(f"{field} must {allowed}, got {_fmt(x)}.")
    return x


def check_positive(field: str, value: object) -> float:
    """Return ``value`` as a finite float > 0, or raise InputError."""
    return check_real(field, value, lo=0.0, lo_open=True)


def check_bool(field: str, value: object) -> bool:
    """Return ``value`` if it is a bool (True or False), or raise InputError."""
    if not isinstance(value, bool):
        raise InputError(f"{field} must be true or false, got {_fmt(value)}.")
    return value


def check_int(field: str, value: object, *, lo: int | None = None, hi: int | None = None) -> int:
    """Return ``value`` as an int inside [lo, hi], or raise InputError."""
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise InputError(f"{field} must be an integer, got {_fmt(value)}.")
    n = int(value)
    if (lo is not None and n < lo) or (hi is not None and n > hi):
        if hi is None:
            allowed = f">= {lo}"
        elif lo is None:
            allowed = f"<= {hi}"
        else:
            allowed = f"in [{lo}, {hi}]"
        raise InputError(f"{field} must be an integer {allowed}, got {_fmt(n)}.")
    return n
