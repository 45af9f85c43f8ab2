"""One validator for numeric parameters: a number (not a bool), finite, in range — with a message that names it.

    >>> number(0.5, "p1", low=0, high=1)
    0.5
    >>> number(True, "g_max", integer=True, low=1)
    Traceback (most recent call last):
    sgim.checks.InvalidNumber: g_max = True is invalid: expected an integer >= 1

Every parameter a user gives (``Config`` fields, environment and teacher parameters, experiment sizes, a
server's numbers) goes through ``number``, so a bool, a string, NaN, an infinity or a huge integer gets the same
one-line message everywhere (``InvalidNumber``, a ``ValueError``; ``Config`` turns it into a ``ConfigError``).
"""

from __future__ import annotations

import math
from numbers import Integral, Real
from typing import Any


class InvalidNumber(ValueError):
    """A parameter is not a number in its range; ``name``, ``value`` and ``expected`` say which and what is accepted."""

    def __init__(self, name: str, value: Any, expected: str):
        self.name, self.value, self.expected = name, value, expected
        shown = f"{value!r:.40}" if not isinstance(value, Integral) or abs(value) < 10**40 else "a huge integer"
        super().__init__(f"{name} = {shown} is invalid: expected {expected}")

    def __reduce__(self):
        return type(self), (self.name, self.value, self.expected)      # survives a process boundary


def accepted_range(integer: bool, low: float | None, high: float | None, low_open: bool, high_open: bool) -> str:
    """'an integer >= 1', 'a number in [0, 1]', 'a positive number', ... (what ``number`` accepts)."""
    kind = "an integer" if integer else "a number"
    if low is not None and high is not None:
        return f"{kind} in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
    if low is not None:
        if low == 0 and low_open:
            return "a positive integer" if integer else "a positive number"
        return f"{kind} {'>' if low_open else '>='} {low:g}"
    if high is not None:
        return f"{kind} {'<' if high_open else '<='} {high:g}"
    return "an integer" if integer else "a finite number"


def number(value: Any, name: str, *, low: float | None = None, high: float | None = None, low_open: bool = False,
           high_open: bool = False, integer: bool = False, accepted: str | None = None) -> Any:
    """``value`` when it is a real number (an integer with ``integer``), not a bool, finite and within the bounds;
    else ``InvalidNumber`` (a ``ValueError``: "<name> = <value> is invalid: expected <accepted>"). Integers come
    back as ``int``, others as ``float``."""
    original = value
    ok = not isinstance(value, bool) and isinstance(value, Integral if integer else Real)
    if ok and not integer:
        try:
            value = float(value)
        except OverflowError:                  # an integer too large for a float (10**400)
            ok = False
        else:
            ok = math.isfinite(value)
    if ok:
        too_low = low is not None and (value <= low if low_open else value < low)
        too_high = high is not None and (value >= high if high_open else value > high)
        ok = not (too_low or too_high)
    if not ok:
        raise InvalidNumber(name, original, accepted or accepted_range(integer, low, high, low_open, high_open))
    return int(value) if integer else value
