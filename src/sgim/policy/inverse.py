"""Inverse models L⁻¹: goal outcome → policy, from the memory's nearest outcomes.

``nearest``: the policy of the nearest stored outcome. ``lwlr``: a locally weighted linear regression of
θ on the outcome over the k nearest (Atkeson et al. 1997), with a Gaussian kernel whose width is the k-th
neighbour's distance, evaluated at the goal; local coordinates use the space's (wrapped) difference, so
periodic outcomes regress correctly across the seam. Both work on batches of goals.

The mapping is redundant: neighbours in outcome space may come from unrelated policies, and regressing
across them yields a policy that reaches neither. With ``policy_width`` the kernel is also Gaussian in
policy space around the nearest neighbour's θ, so the regression interpolates only among policies of the
same family and falls back to the nearest neighbour when there is none.

How the model follows the memory's density (``lwlr_density``). ``adaptive`` (default) regresses on the k
nearest *distinct* outcomes (``neighbourhood.py``: copies of one movement collapse to one), measures the
local coordinates in units of the kernel width (the ridge is relative to the neighbours' spread, so it
shrinks the slopes by the same factor however dense the memory grows), cuts the policy kernel at
``FAMILY_CUT`` widths and keeps the answer a convex combination of stored policies (so it stays where the
outcome type is produced). ``fixed`` (the earlier model, kept for the thrower's pinned run and as an
ablation) takes the k nearest stored outcomes, copies included, with an absolute ridge: as copies pile up
and neighbours bunch together, L⁻¹ is pulled to the neighbours' mean and the error rises with data.

Whatever the neighbours, L⁻¹ is finite: a goal whose regression is singular or overflows (outcomes so
large that their squares are inf) gets its nearest neighbour's θ (``intercepts``, ``finite_or_nearest``).
"""

from __future__ import annotations

import contextlib

import numpy as np

from ..spaces import OutcomeSpace
from .families import families, members
from .neighbourhood import distinct_nearest

FAMILY_CUT = 1.0  # [unpublished] the adaptive LWLR's policy kernel ends at this many widths


def lwlr(space: OutcomeSpace, goals: np.ndarray, dists: np.ndarray, outcomes: np.ndarray,
         thetas: np.ndarray, ridge: float, policy_width: float = 0.0, adaptive: bool = False,
         reach: bool = False, offsets: np.ndarray | None = None) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """θ at each goal by Gaussian-weighted linear regression on its neighbours.

    Args:
        goals: (n, d); dists: (n, k) normalised distances (inf where a neighbour is missing);
        outcomes: (n, k, d) neighbour outcomes; thetas: (n, k, p) their policies; ridge: penalty on slopes;
        policy_width: width of the policy-space kernel around the nearest neighbour's θ (0: none);
        adaptive: the model that follows the density (``lwlr_density = "adaptive"``): local coordinates
        in units of the kernel width (``in_kernel_units``), the policy kernel cut at ``FAMILY_CUT`` widths
        (``family_weights``) and non-negative equivalent weights (``nonnegative_weights``).
        reach: with ``adaptive``, also return each answer's reach (``families.py``).
        offsets: ``space.difference(outcomes, goals)`` when the caller has it (n, k, d).
    Returns:
        (n, p) finite policies (not clipped), and with ``reach`` the (n,) reaches.
    """
    with np.errstate(all="ignore"):          # overflow is caught by ``finite_or_nearest``, which falls back
        out = _lwlr(space, goals, dists, outcomes, thetas, ridge, policy_width, adaptive, offsets)
    return out if reach else out[0]


def _lwlr(space: OutcomeSpace, goals: np.ndarray, dists: np.ndarray, outcomes: np.ndarray,
          thetas: np.ndarray, ridge: float, policy_width: float, adaptive: bool, offsets: np.ndarray | None
          ) -> tuple[np.ndarray, np.ndarray | None]:
    valid = np.isfinite(dists)
    masked = np.where(valid, dists, 0.0)
    width = masked.max(axis=1, keepdims=True)
    weights = np.where(valid, np.exp(-0.5 * np.square(np.divide(masked, width, out=np.zeros_like(dists),
                                                                where=width > 0))), 0.0)
    if policy_width > 0:
        weights = weights * family_weights(thetas, policy_width, FAMILY_CUT if adaptive else np.inf)
    if offsets is None:
        offsets = space.difference(outcomes, goals[:, None, :])
    offsets = offsets / space.diagonal
    local = in_kernel_units(offsets, width) if adaptive else offsets
    design = np.concatenate([np.ones((*dists.shape, 1)), np.where(valid[..., None], local, 0.0)], axis=2)
    penalty = np.eye(design.shape[2]) * ridge
    penalty[0, 0] = 0.0
    thetas = np.where(valid[..., None], thetas, 0.0)
    nearest = thetas[:, 0, :]
    if adaptive:
        ell = by_rows(lambda rows: nonnegative_weights(design[rows], weights[rows], penalty), weights.shape)
        unknown = np.isnan(ell)                       # (ℓ is finite or NaN: ``nonnegative_weights``)
        fell_back = unknown.any(axis=1)
        reach = _norm(np.einsum("nk,nkd->nd", np.where(unknown, 0.0, ell), np.where(valid[..., None], offsets, 0.0)))
        reach = np.where(fell_back, _norm(offsets[:, 0]), reach)      # the nearest's θ
        return finite_or_nearest(np.einsum("nk,nkp->np", ell, thetas), nearest), reach
    weighted = design * weights[..., None]
    gram = np.einsum("nki,nkj->nij", weighted, design)
    rhs = np.einsum("nki,nkp->nip", weighted, thetas)
    return intercepts(gram + penalty, rhs, ridge, nearest), None


def lwlr_by_reach(space: OutcomeSpace, goals: np.ndarray, dists: np.ndarray, outcomes: np.ndarray,
                  thetas: np.ndarray, config) -> np.ndarray:
    """The adaptive LWLR on each goal's best-reaching family among ``config.lwlr_families`` (``families.py``)."""
    k = config.k_neighbours
    valid = np.isfinite(dists)
    label = families(thetas, valid, FAMILY_CUT * config.lwlr_policy_width, config.lwlr_families)
    offsets = np.where(valid[..., None], space.difference(outcomes, goals[:, None, :]), 0.0)
    local = dists[:, min(k, dists.shape[1]) - 1]                  # the k-th nearest distinct outcome (inf: fewer)
    n_families = config.lwlr_families
    columns, present = members(label, n_families, k, offsets)
    nearest = dists[np.arange(len(goals))[:, None], columns[:, :, 0]]
    eligible = present[:, :, 0] & ((np.arange(n_families) == 0) | (nearest <= local[:, None]))
    none = ~eligible.any(axis=0)                     # the first family no goal may use ends the search for all
    if none.any():
        eligible[:, np.argmax(none):] = False
    goal_of, family_of = np.nonzero(eligible)        # one regression per (goal, family), all at once
    best = np.zeros((len(goals), thetas.shape[2]))
    if not len(goal_of):                             # no goal with a stored outcome (the caller masks them)
        return best
    pick = (goal_of[:, None], columns[goal_of, family_of])
    policies, reach = lwlr(space, goals[goal_of], np.where(present[goal_of, family_of], dists[pick], np.inf),
                           outcomes[pick], thetas[pick], config.lwlr_ridge, config.lwlr_policy_width, adaptive=True,
                           reach=True, offsets=offsets[pick])
    best_reach = np.full(len(goals), np.inf)
    for family in range(n_families):                 # the smallest reach, ties to the nearer family
        at = np.flatnonzero(family_of == family)
        rows = goal_of[at]
        better = reach[at] < best_reach[rows]
        best[rows[better]], best_reach[rows[better]] = policies[at[better]], reach[at[better]]
    return best


def _fit(gram: np.ndarray, rhs: np.ndarray, ridge: float) -> np.ndarray:
    return np.linalg.solve(gram, rhs) if ridge > 0 else np.linalg.pinv(gram) @ rhs


def by_rows(solve, shape: tuple[int, ...]) -> np.ndarray:
    """``solve(rows)`` for all goals at once; when one singular system fails the batch, goal by goal, NaN for
    the goals whose system is singular."""
    try:
        return solve(slice(None))
    except np.linalg.LinAlgError:
        out = np.full(shape, np.nan)
        for i in range(shape[0]):
            with contextlib.suppress(np.linalg.LinAlgError):
                out[i] = solve(slice(i, i + 1))[0]
        return out


def finite_or_nearest(policies: np.ndarray, nearest: np.ndarray) -> np.ndarray:
    """``policies`` (n, p), with the nearest neighbour's θ for every goal whose policy is not finite."""
    return np.where(np.isfinite(policies).all(axis=1, keepdims=True), policies, nearest)


def intercepts(gram: np.ndarray, rhs: np.ndarray, ridge: float, nearest: np.ndarray) -> np.ndarray:
    """θ at each goal from its normal equations (n, q, q)·β = (n, q, p); ``nearest`` (n, p) where they are
    singular or not finite, so that a policy is always finite."""
    beta = by_rows(lambda rows: _fit(gram[rows], rhs[rows], ridge), rhs.shape)
    return finite_or_nearest(beta[:, 0, :], nearest)


def equivalent_weights(design: np.ndarray, weights: np.ndarray, penalty: np.ndarray) -> np.ndarray:
    """ℓ (n, k) with L⁻¹(goal) = Σ ℓ_i θ_i for the weighted ridge regression on ``design`` (n, k, 1 + d)."""
    weighted = design * weights[..., None]
    gram = np.einsum("nki,nkj->nij", weighted, design)
    rows = weighted.transpose(0, 2, 1)
    hat = np.linalg.solve(gram + penalty, rows) if penalty.any() else np.linalg.pinv(gram) @ rows
    return hat[:, 0, :]


def nonnegative_weights(design: np.ndarray, weights: np.ndarray, penalty: np.ndarray) -> np.ndarray:
    """Equivalent weights ℓ ≥ 0 (sum 1): neighbours with a negative ℓ are dropped and the fit redone.

    A negative ℓ_i extrapolates away from stored policies, off the set that produces the outcome type
    (placing is the thin set |φ̇| < v_max; a fit leaning on a far neighbour ends just above it). Dropping
    them (an active set, at most k rounds) keeps L⁻¹ a convex combination of stored policies of the type:
    between two neighbours that bracket the goal it still interpolates exactly, and a goal beyond every
    neighbour gets the nearest one.
    """
    weights = weights.copy()
    ell = equivalent_weights(design, weights, penalty)
    for _ in range(weights.shape[1]):
        negative = (ell < 0) & (weights > 0)
        rows = np.flatnonzero(negative.any(axis=1))
        if not len(rows):
            break
        weights[rows] = np.where(negative[rows], 0.0, weights[rows])
        ell[rows] = equivalent_weights(design[rows], weights[rows], penalty)
    ell = np.where(weights > 0, np.maximum(ell, 0.0), 0.0)
    total = ell.sum(axis=1, keepdims=True)
    # no positive weight (or NaN from an overflowing design): NaN, so that the caller falls back to the nearest
    # neighbour's θ instead of returning the zero policy, which no stored movement has
    return np.divide(ell, total, out=np.full_like(ell, np.nan), where=total > 0)


def family_weights(thetas: np.ndarray, width: float, cut: float = np.inf) -> np.ndarray:
    """Gaussian weights (n, k) in policy space around each goal's nearest neighbour's θ, 0 beyond ``cut`` widths.

    The cut keeps L⁻¹ inside one family of policies: a Gaussian tail still gives a policy 1.8 widths away
    (another family, e.g. a movement found by goal-directed exploration that reaches a nearby outcome in
    another way) a fifth of the weight, and the blend of two families may produce neither's outcome type
    (placing needs |φ̇| < v_max: a blend of two placing policies from different families ends just above it).
    Mimicry's ε-copies (about 0.09 from their demonstration) belong to its family at the default width. With
    no neighbour in the family, L⁻¹ is the nearest neighbour's θ, which is known to produce the type.
    """
    gap = _norm(thetas - thetas[:, :1, :]) / width
    return np.where(gap <= cut, np.exp(-0.5 * np.square(gap)), 0.0)


def _norm(x: np.ndarray) -> np.ndarray:
    """``np.linalg.norm(x, axis=-1)`` by the same arithmetic, without its Python-level dispatch (hot path)."""
    return np.sqrt(np.add.reduce(x * x, axis=-1))


def in_kernel_units(local: np.ndarray, width: np.ndarray) -> np.ndarray:
    """Local coordinates (n, k, d) divided by each goal's kernel width (n, 1), where it is positive.

    The ridge then penalises slopes per kernel width: the design's spread is O(1) whatever the density,
    so the shrinkage of the slopes no longer grows as the neighbours bunch together.
    """
    scale = np.where(width > 0, width, 1.0)[..., None]
    return local / scale


def from_neighbours(space: OutcomeSpace, goals: np.ndarray, dists: np.ndarray, outcomes: np.ndarray,
                    thetas: np.ndarray, config, policy_space) -> np.ndarray:
    """L⁻¹ of each goal from its neighbours (nearest first, as ``Memory.nearest`` gives them), clipped to the box.

    ``config`` provides ``inverse_model``, ``lwlr_ridge``, ``lwlr_policy_width`` and ``lwlr_density``.
    """
    if config.inverse_model == "nn":
        policies = thetas[:, 0, :]
    elif distinct(config) and config.lwlr_policy_width > 0:
        policies = lwlr_by_reach(space, goals, dists, outcomes, thetas, config)
    else:
        policies = lwlr(space, goals, dists, outcomes, thetas, config.lwlr_ridge, config.lwlr_policy_width,
                        adaptive=config.lwlr_density == "adaptive")
    return policy_space.clip(policies)


def neighbours_needed(config) -> int:
    """How many neighbours L⁻¹ reads (the adaptive LWLR: k for each family it considers)."""
    if config.inverse_model == "nn":
        return 1
    families_read = config.lwlr_families if distinct(config) and config.lwlr_policy_width > 0 else 1
    return config.k_neighbours * families_read


def distinct(config) -> bool:
    """Whether L⁻¹ regresses on distinct outcomes only (the adaptive LWLR)."""
    return config.inverse_model == "lwlr" and config.lwlr_density == "adaptive"


def neighbours(memory, space_name: str, goals: np.ndarray, config,
               first: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The neighbours L⁻¹ regresses on: distances, movement ids, outcomes (``first``: a query already made)."""
    k = neighbours_needed(config)
    if distinct(config):
        return distinct_nearest(memory, space_name, goals, k, first)
    if first is not None:
        return tuple(part[:, :k] for part in first)
    return memory.nearest(space_name, goals, k)


def infer(memory, space_name: str, goals: np.ndarray, config, policy_space) -> tuple[np.ndarray, np.ndarray]:
    """L⁻¹ for each goal: (n, p) policies clipped to the box, and a mask of goals with any stored outcome."""
    goals = np.atleast_2d(np.asarray(goals, dtype=float))
    dists, ids, outcomes = neighbours(memory, space_name, goals, config)
    known = ids[:, 0] >= 0
    if not known.any():
        return np.zeros((len(goals), policy_space.dim)), known
    thetas = memory.thetas.view()[np.maximum(ids, 0)]
    return from_neighbours(memory.index[space_name].space, goals, dists, outcomes, thetas, config, policy_space), known
