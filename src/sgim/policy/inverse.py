"""Inverse models L⁻¹: goal outcome → policy, from the memory's nearest outcomes.

``nearest``: the policy of the nearest stored outcome. ``lwlr``: a locally weighted linear regression of
θ on the outcome over the k nearest (Atkeson et al. 1997), with a Gaussian kernel whose width is the k-th
neighbour's distance, evaluated at the goal; local coordinates use the space's (wrapped) difference, so
periodic outcomes regress correctly across the seam. Both work on batches of goals.

The mapping is redundant: neighbours in outcome space may come from unrelated policies, and regressing
across them yields a policy that reaches neither. With ``policy_width`` the kernel is also Gaussian in
policy space around the nearest neighbour's θ, so the regression interpolates only among policies of the
same family and falls back to the nearest neighbour when there is none.

Whatever the neighbours, L⁻¹ is finite: a goal whose regression is singular or overflows (outcomes so
large that their squares are inf) gets its nearest neighbour's θ (``intercepts``).
"""

from __future__ import annotations

import contextlib

import numpy as np

from ..spaces import OutcomeSpace


def lwlr(space: OutcomeSpace, goals: np.ndarray, dists: np.ndarray, outcomes: np.ndarray,
         thetas: np.ndarray, ridge: float, policy_width: float = 0.0) -> np.ndarray:
    """θ at each goal by Gaussian-weighted linear regression on its neighbours.

    Args:
        goals: (n, d); dists: (n, k) normalised distances (inf where a neighbour is missing);
        outcomes: (n, k, d) neighbour outcomes; thetas: (n, k, p) their policies; ridge: penalty on slopes;
        policy_width: width of the policy-space kernel around the nearest neighbour's θ (0: none).
    Returns:
        (n, p) finite policies (not clipped).
    """
    with np.errstate(all="ignore"):          # overflow is caught by ``intercepts``, which falls back
        return _lwlr(space, goals, dists, outcomes, thetas, ridge, policy_width)


def _lwlr(space: OutcomeSpace, goals: np.ndarray, dists: np.ndarray, outcomes: np.ndarray,
          thetas: np.ndarray, ridge: float, policy_width: float) -> np.ndarray:
    valid = np.isfinite(dists)
    width = np.max(np.where(valid, dists, 0.0), axis=1, keepdims=True)
    weights = np.where(valid, np.exp(-0.5 * np.square(np.divide(
        np.where(valid, dists, 0.0), width, out=np.zeros_like(dists), where=width > 0))), 0.0)
    if policy_width > 0:
        gap = np.linalg.norm(thetas - thetas[:, :1, :], axis=2)
        weights = weights * np.exp(-0.5 * np.square(gap / policy_width))
    local = space.difference(outcomes, goals[:, None, :]) / space.diagonal
    design = np.concatenate([np.ones((*dists.shape, 1)), np.where(valid[..., None], local, 0.0)], axis=2)
    weighted = design * weights[..., None]
    gram = np.einsum("nki,nkj->nij", weighted, design)
    penalty = np.eye(design.shape[2]) * ridge
    penalty[0, 0] = 0.0
    rhs = np.einsum("nki,nkp->nip", weighted, np.where(valid[..., None], thetas, 0.0))
    return intercepts(gram + penalty, rhs, ridge, thetas[:, 0, :])


def _fit(gram: np.ndarray, rhs: np.ndarray, ridge: float) -> np.ndarray:
    return np.linalg.solve(gram, rhs) if ridge > 0 else np.linalg.pinv(gram) @ rhs


def intercepts(gram: np.ndarray, rhs: np.ndarray, ridge: float, nearest: np.ndarray) -> np.ndarray:
    """θ at each goal from its normal equations (n, q, q)·β = (n, q, p); ``nearest`` (n, p) where they are
    singular or not finite, so that a policy is always finite."""
    try:
        beta = _fit(gram, rhs, ridge)
    except np.linalg.LinAlgError:            # one singular system fails the whole batch: solve them one by one
        beta = np.full(rhs.shape, np.nan)
        for i in range(len(gram)):
            with contextlib.suppress(np.linalg.LinAlgError):
                beta[i] = _fit(gram[i], rhs[i], ridge)
    policies = beta[:, 0, :]
    return np.where(np.isfinite(policies).all(axis=1, keepdims=True), policies, nearest)


def from_neighbours(space: OutcomeSpace, goals: np.ndarray, dists: np.ndarray, outcomes: np.ndarray,
                    thetas: np.ndarray, config, policy_space) -> np.ndarray:
    """L⁻¹ of each goal from its neighbours (nearest first, as ``Memory.nearest`` gives them), clipped to the box.

    ``config`` provides ``inverse_model``, ``lwlr_ridge`` and ``lwlr_policy_width``.
    """
    if config.inverse_model == "nn":
        policies = thetas[:, 0, :]
    else:
        policies = lwlr(space, goals, dists, outcomes, thetas, config.lwlr_ridge, config.lwlr_policy_width)
    return policy_space.clip(policies)


def neighbours_needed(config) -> int:
    """How many neighbours L⁻¹ reads."""
    return 1 if config.inverse_model == "nn" else config.k_neighbours


def infer(memory, space_name: str, goals: np.ndarray, config, policy_space) -> tuple[np.ndarray, np.ndarray]:
    """L⁻¹ for each goal: (n, p) policies clipped to the box, and a mask of goals with any stored outcome."""
    goals = np.atleast_2d(np.asarray(goals, dtype=float))
    dists, ids, outcomes = memory.nearest(space_name, goals, neighbours_needed(config))
    known = ids[:, 0] >= 0
    if not known.any():
        return np.zeros((len(goals), policy_space.dim)), known
    thetas = memory.thetas.view()[np.maximum(ids, 0)]
    return from_neighbours(memory.index[space_name].space, goals, dists, outcomes, thetas, config, policy_space), known
