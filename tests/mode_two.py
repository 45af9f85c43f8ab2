"""Mode 2's distribution over (leaf, strategy) pairs, written out from the formula, to check the learner's sampler."""

import numpy as np


def probabilities(mapping) -> tuple[np.ndarray, np.ndarray]:
    """Flat indices of live pairs into ``mapping.interest``, and their probabilities.

    P(pair) = (interest − min) / Σ(interest − min), min and sum over all live pairs; uniform when the sum is 0.
    The weights are divided by their maximum first, so huge progresses cannot overflow.
    """
    flat = mapping.interest.ravel()
    pairs = np.flatnonzero(~np.isnan(flat))
    weights = flat[pairs] - flat[pairs].min()
    top = weights.max()
    if not top > 0:
        return pairs, np.full(len(pairs), 1.0 / len(pairs))
    weights = weights / top
    return pairs, weights / weights.sum()
