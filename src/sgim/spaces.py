"""Spaces: the policy box Π and the outcome spaces T_i with their normalised distance J_i.

``Box`` is an axis-aligned box of R^dim. ``OutcomeSpace`` is a box that also knows how far apart two
outcomes are, as a number in [0, 1]::

    >>> import numpy as np, sgim
    >>> throw = sgim.OutcomeSpace([-10, 0], [10, 10])               # Euclidean / diagonal
    >>> round(throw.distance([0, 0], [10, 5]), 4)                    # sqrt(125) / sqrt(500)
    0.5
    >>> angle = sgim.OutcomeSpace([-np.pi], [np.pi], periodic=True)  # |wrap(a - b)| / pi
    >>> round(angle.distance([3.0], [-3.0]), 4)
    0.0901

Outcomes may lie outside their space's box (a ball can land beyond the box the goals are drawn from);
distances are clipped to 1, so "further than the diagonal" and "not produced at all" count the same.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

Distance = Callable[[np.ndarray, np.ndarray], np.ndarray]


def _vector(values, name: str) -> np.ndarray:
    arr = np.array(values, dtype=float).reshape(-1)
    if arr.size == 0:
        raise ValueError(f"{name} is empty: a space needs at least one dimension")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


class Box:
    """The axis-aligned box ``[low, high]`` of R^dim (``low < high`` in every dimension)."""

    def __init__(self, low: Sequence[float] | np.ndarray, high: Sequence[float] | np.ndarray):
        self.low = _vector(low, "low")
        self.high = _vector(high, "high")
        if self.low.shape != self.high.shape:
            raise ValueError(f"low has {self.low.size} dimensions but high has {self.high.size}")
        if np.any(self.low >= self.high):
            bad = int(np.argmax(self.low >= self.high))
            raise ValueError(f"low must be < high in every dimension; dimension {bad} has "
                             f"low={self.low[bad]} >= high={self.high[bad]}")

    @property
    def dim(self) -> int:
        """Number of dimensions."""
        return self.low.size

    @property
    def width(self) -> np.ndarray:
        """``high - low`` per dimension."""
        return self.high - self.low

    def contains(self, x: Sequence[float] | np.ndarray) -> bool | np.ndarray:
        """Whether ``x`` (shape ``(dim,)``, or ``(n, dim)`` for an array of answers) lies in the box."""
        x = np.asarray(x, dtype=float)
        inside = np.all((x >= self.low) & (x <= self.high), axis=-1)
        return bool(inside) if inside.ndim == 0 else inside

    def sample(self, rng: np.random.Generator, n: int | None = None) -> np.ndarray:
        """Uniform draw(s) from the box: shape ``(dim,)``, or ``(n, dim)`` when ``n`` is given."""
        size = self.dim if n is None else (n, self.dim)
        return self.low + self.width * rng.random(size)

    def clip(self, x: np.ndarray) -> np.ndarray:
        """``x`` projected onto the box."""
        return np.clip(x, self.low, self.high)

    def check(self, x: Sequence[float] | np.ndarray, name: str = "theta") -> np.ndarray:
        """``x`` as a float array of shape ``(dim,)`` or ``(n, dim)``; ``ValueError`` naming the problem otherwise."""
        arr = np.asarray(x, dtype=float)
        if arr.ndim not in (1, 2) or arr.shape[-1] != self.dim:
            raise ValueError(f"{name} must have shape ({self.dim},) or (n, {self.dim}), got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be finite")
        outside = (arr < self.low) | (arr > self.high)
        if outside.any():
            row, col = np.argwhere(outside)[0] if arr.ndim == 2 else (None, int(np.argmax(outside)))
            value = arr[row, col] if row is not None else arr[col]
            where = f"row {row}, " if row is not None else ""
            raise ValueError(f"{name} is outside the policy box: {where}dimension {col} is {value:.6g}, "
                             f"allowed [{self.low[col]:.6g}, {self.high[col]:.6g}]")
        return arr

    def __eq__(self, other: object) -> bool:
        return (type(other) is type(self) and np.array_equal(self.low, other.low)
                and np.array_equal(self.high, other.high))

    def __hash__(self) -> int:
        return hash((self.low.tobytes(), self.high.tobytes()))

    def __repr__(self) -> str:
        return f"{type(self).__name__}(low={self.low.tolist()}, high={self.high.tolist()})"


class OutcomeSpace(Box):
    """An outcome type T_i: a box of goals plus a normalised distance ``J_i`` in [0, 1].

    Args:
        low, high: the box goals are drawn from (and the benchmark covers).
        periodic: ``True`` (every dimension) or one flag per dimension. A periodic dimension wraps with
            period ``high - low``: differences are taken modulo the period, into ``[-period/2, period/2)``.
        distance: optional metric ``distance(a, b) -> array`` broadcasting over leading axes, returning
            values in [0, 1]. When omitted, ``J = min(|difference(a, b)| / diagonal, 1)`` with the diagonal
            counting half a period on periodic dimensions (so a 1-D angle gives ``|wrap(a - b)| / pi``).
            A custom metric cannot use the k-d tree index, so memory queries become linear in memory size.
    """

    def __init__(self, low, high, periodic: bool | Sequence[bool] = False, distance: Distance | None = None):
        super().__init__(low, high)
        flags = np.broadcast_to(np.asarray(periodic, dtype=bool), (self.dim,)).copy()
        flags.setflags(write=False)
        self.periodic = flags
        self.period = np.where(flags, self.width, 0.0)
        self.period.setflags(write=False)
        self.diagonal = float(np.sqrt(np.sum(np.where(flags, self.width / 2, self.width) ** 2)))
        if distance is not None and not callable(distance):
            raise ValueError(f"distance must be callable, got {type(distance).__name__}")
        self.custom_distance = distance
        if distance is not None:
            self._check_distance()
        self._periods = self.period.tolist()

    def difference(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """``a - b``, wrapped into ``[-period/2, period/2)`` on periodic dimensions."""
        diff = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
        if self.periodic.any():
            wrapped = diff - self.period * np.floor(diff / np.where(self.periodic, self.period, 1.0) + 0.5)
            diff = np.where(self.periodic, wrapped, diff)
        return diff

    def distance(self, a: np.ndarray, b: np.ndarray) -> float | np.ndarray:
        """Normalised distance J(a, b) in [0, 1]; broadcasts over leading axes."""
        if self.custom_distance is None and type(a) is np.ndarray and type(b) is np.ndarray and a.ndim == b.ndim == 1:
            return self._pair(a.tolist(), b.tolist())
        if self.custom_distance is not None:
            d = np.clip(np.asarray(self.custom_distance(np.asarray(a, float), np.asarray(b, float))), 0.0, 1.0)
        else:
            d = np.minimum(np.linalg.norm(self.difference(a, b), axis=-1) / self.diagonal, 1.0)
        return float(d) if np.ndim(d) == 0 else d

    def _check_distance(self) -> None:
        """A custom metric must broadcast: (n, dim) against (dim,) gives n finite values >= 0 (clipped to 1)."""
        a = np.stack([self.low, self.high, (self.low + self.high) / 2])
        name = getattr(self.custom_distance, "__name__", "distance")
        try:
            d = np.asarray(self.custom_distance(a, self.low.copy()), dtype=float)
        except Exception as exc:
            raise ValueError(f"distance {name}(a, b) must broadcast over leading axes: called with a of shape "
                             f"{a.shape} and b of shape {self.low.shape} it raised {type(exc).__name__}: "
                             f"{exc}") from None
        if d.shape != (3,) or not np.all(np.isfinite(d)) or np.any(d < 0):
            raise ValueError(f"distance {name}(a, b) must broadcast over leading axes and return values >= 0: "
                             f"called with a of shape {a.shape} and b of shape {self.low.shape} it returned "
                             f"{d.tolist() if d.size < 10 else d.shape}")

    def _pair(self, a: list[float], b: list[float]) -> float:
        """J for one pair, on Python floats: the same operations, in the same order, as the numpy path."""
        total = 0.0
        for x, y, period in zip(a, b, self._periods, strict=True):
            d = x - y
            if period:
                d = d - period * math.floor(d / period + 0.5)
            total = total + d * d
        return min(math.sqrt(total) / self.diagonal, 1.0)

    def __eq__(self, other: object) -> bool:
        return (super().__eq__(other) and np.array_equal(self.periodic, other.periodic)
                and self.custom_distance is other.custom_distance)

    def __hash__(self) -> int:
        return hash((super().__hash__(), self.periodic.tobytes()))

    def __repr__(self) -> str:
        extra = ""
        if self.periodic.any():
            extra += f", periodic={self.periodic.tolist()}"
        if self.custom_distance is not None:
            extra += f", distance={getattr(self.custom_distance, '__name__', self.custom_distance)!r}"
        return f"OutcomeSpace(low={self.low.tolist()}, high={self.high.tolist()}{extra})"
