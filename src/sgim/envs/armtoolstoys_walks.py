"""The cat's and dog's random-walk increments of ArmToolsToys movements, one generator per movement, fast.

A movement's increments are ``np.random.default_rng([seed, *w]).normal(0, step, size)``, ``w`` the four 32-bit
words of the BLAKE2b-128 digest of θ's float64 bytes (−0.0 read as 0.0). Building that generator costs most of
a movement: numpy's ``SeedSequence`` mixes the entropy word by word in Python-facing code (about 40 µs). Here
the same mixing (numpy's published SeedSequence algorithm, the hash of O'Neill's ``seed_seq``) runs on a whole
batch of movements at once as uint64 array arithmetic, and the 128-bit PCG64 state it seeds is set on one
reused generator: the draws are bit for bit those of ``default_rng([seed, *w])``. ``derived_matches_numpy``
compares the two once per process; if numpy ever changes its seeding, every movement takes numpy's own path.
"""

from __future__ import annotations

import hashlib
from functools import cache

import numpy as np

# numpy.random.SeedSequence's constants (numpy/random/bit_generator.pyx)
_INIT_A, _MULT_A, _INIT_B, _MULT_B = 0x43B0D7E5, 0x931E8875, 0x8B51F9DD, 0x58F38DED
_MIX_L, _MIX_R = 0xCA01F9DD, 0x4973F715
_M32 = 0xFFFFFFFF
_POOL = 4
# PCG64's default 128-bit multiplier (numpy/random/src/pcg64/pcg64.h)
_PCG_MULT = (2549297995355413924 << 64) + 4865540595714422341
_M128 = (1 << 128) - 1


def digests(thetas: np.ndarray) -> np.ndarray:
    """(m, 4) uint64 holding the four little-endian 32-bit words of each θ's BLAKE2b-128 digest."""
    data = np.ascontiguousarray(thetas, dtype="<f8") + 0.0          # + 0.0: −0.0 hashes as 0.0
    raw = b"".join(hashlib.blake2b(row.tobytes(), digest_size=16).digest() for row in data)
    return np.frombuffer(raw, dtype="<u4").reshape(len(data), 4).astype(np.uint64)


def seed_words(seed: int) -> list[int]:
    """The 32-bit words numpy makes of a non-negative integer seed (least significant first; 0 is [0])."""
    words = []
    while True:
        words.append(seed & _M32)
        seed >>= 32
        if not seed:
            return words


def _pool(entropy: list) -> list:
    """SeedSequence.mix_entropy on a list of words (Python ints, or uint64 arrays: one column per movement)."""
    constant = _INIT_A

    def hashmix(value):
        nonlocal constant
        value = value ^ constant
        constant = (constant * _MULT_A) & _M32
        value = (value * constant) & _M32
        return value ^ (value >> 16)

    def mix(x, y):
        result = (_MIX_L * x - _MIX_R * y) & _M32
        return result ^ (result >> 16)

    zero = entropy[0] * 0
    pool = [hashmix(entropy[i] if i < len(entropy) else zero) for i in range(_POOL)]
    for source in range(_POOL):
        for target in range(_POOL):
            if source != target:
                pool[target] = mix(pool[target], hashmix(pool[source]))
    for extra in entropy[_POOL:]:
        for target in range(_POOL):
            pool[target] = mix(pool[target], hashmix(extra))
    return pool


def _state_words(pool: list) -> list:
    """SeedSequence.generate_state(4, uint64): four 64-bit words (Python ints or uint64 arrays)."""
    constant = _INIT_B
    words = []
    for i in range(8):
        value = pool[i % _POOL] ^ constant
        constant = (constant * _MULT_B) & _M32
        value = (value * constant) & _M32
        words.append(value ^ (value >> 16))
    return [words[2 * j] | (words[2 * j + 1] << 32) for j in range(4)]


def pcg64_state(words: tuple[int, int, int, int]) -> dict:
    """The PCG64 state numpy seeds from four 64-bit words (pcg64_set_seed: state, then increment)."""
    start = (words[0] << 64) + words[1]
    increment = ((((words[2] << 64) + words[3]) << 1) | 1) & _M128
    state = (increment + start) & _M128                       # step from 0, add the initial state ...
    state = (state * _PCG_MULT + increment) & _M128           # ... and step again
    return {"bit_generator": "PCG64", "state": {"state": state, "inc": increment}, "has_uint32": 0, "uinteger": 0}


def states(seed: int, digest_words: np.ndarray) -> list[dict]:
    """The PCG64 state of ``default_rng([seed, *w])`` for each row ``w`` of ``digest_words`` (m, 4)."""
    if len(digest_words) <= 8:                                # Python ints beat numpy on a few rows
        rows = [[*seed_words(seed), *map(int, w)] for w in digest_words.tolist()]
        return [pcg64_state(tuple(_state_words(_pool(row)))) for row in rows]
    prefix = [np.full(len(digest_words), w, dtype=np.uint64) for w in seed_words(seed)]
    columns = _state_words(_pool([*prefix, *digest_words.T]))
    return [pcg64_state(row) for row in zip(*(c.tolist() for c in columns), strict=True)]


class Walks:
    """Per-movement random-walk increments, drawn from the per-movement generators (see the module docstring)."""

    def __init__(self, seed: int, step: float, shape: tuple[int, ...]):
        self.seed, self.step, self.shape = seed, step, shape
        self._bits = np.random.PCG64(0)
        self._draw = np.random.Generator(self._bits)
        self.fast = derived_matches_numpy()

    def reference(self, thetas: np.ndarray) -> np.ndarray:
        """The increments from numpy's own ``default_rng([seed, *w])`` (the definition; slower)."""
        out = np.empty((len(thetas), *self.shape))
        for i, words in enumerate(digests(thetas).tolist()):
            out[i] = np.random.default_rng([self.seed, *words]).normal(0.0, self.step, size=self.shape)
        return out

    def __call__(self, thetas: np.ndarray) -> np.ndarray:
        """(m, *shape) increments of an (m, p) array of policies."""
        if not self.fast:
            return self.reference(thetas)
        out = np.empty((len(thetas), *self.shape))
        for i, state in enumerate(states(self.seed, digests(thetas))):
            self._bits.state = state
            out[i] = self._draw.normal(0.0, self.step, size=self.shape)
        return out


@cache
def derived_matches_numpy() -> bool:
    """Whether the derived PCG64 states equal numpy's for a few seeds and digests (checked once per process)."""
    rng = np.random.default_rng(12345)
    words = rng.integers(0, 2**32, size=(12, 4), dtype=np.uint64)
    for seed in (0, 7, 2**40 + 3):
        expected = [np.random.default_rng([seed, *w]).bit_generator.state for w in words.tolist()]
        if states(seed, words) != expected or states(seed, words[:2]) != expected[:2]:
            return False
    return True
