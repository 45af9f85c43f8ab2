"""Shapes the environments draw with for ``sgim teach`` (docs/your-own-environment.md §8): polylines of (x, y)."""

from __future__ import annotations

import math

import numpy as np

Polyline = list[tuple[float, float]]


def circle(x: float, y: float, radius: float, n: int = 12) -> Polyline:
    """A circle around (x, y), as a closed polyline of ``n`` sides."""
    return [(x + radius * math.cos(a), y + radius * math.sin(a)) for a in np.linspace(0, 2 * math.pi, n + 1).tolist()]


def cross(x: float, y: float, size: float) -> list[Polyline]:
    """An × of half-width ``size`` at (x, y)."""
    return [[(x - size, y - size), (x + size, y + size)], [(x - size, y + size), (x + size, y - size)]]


def landing(x: float, apex: float, size: float, bar: float) -> list[Polyline]:
    """A throw as a scene draws it: an × of half-width ``size`` where it lands at (x, 0), a line up to its apex
    height and a bar of half-width ``bar`` there."""
    return [*cross(x, 0.0, size), [(x, 0.0), (x, apex)], [(x - bar, apex), (x + bar, apex)]]


def box(x0: float, y0: float, x1: float, y1: float) -> Polyline:
    """The outline of the box [x0, x1] × [y0, y1]."""
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)]


def path_with_marks(points: np.ndarray, size: float) -> list[Polyline]:
    """A path through ``points`` (n, 2), a small circle on each point and a cross on the last (where it ends)."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    lines: list[Polyline] = [[(float(x), float(y)) for x, y in points]]
    lines += [circle(float(x), float(y), size, 8) for x, y in points[:-1]]
    return lines + cross(float(points[-1, 0]), float(points[-1, 1]), size)
