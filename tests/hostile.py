"""Environments of the kind a robot gives: they raise, return wild numbers or strings, are slow.

Importable as ``hostile`` (tests/ is on the path of the test process; the CLI tests put it on PYTHONPATH),
so ``sgim run`` files name them as ``factory = "hostile:RaisingArm"``. Each is a small valid arm that
misbehaves in one way, deterministically (a function of θ), so pool workers and tests agree.
"""

import time

import numpy as np

import sgim


class Arm:
    """A valid 2-joint arm: hand = (θ0 + θ1, θ0 − θ1) in [-2, 2]²; a 3 × 3 grid of benchmark goals."""

    policy_space = sgim.Box([-1, -1], [1, 1])
    outcome_spaces = {"hand": sgim.OutcomeSpace([-2, -2], [2, 2])}

    def hand(self, theta):
        return np.array([theta[0] + theta[1], theta[0] - theta[1]])

    def execute(self, theta):
        return {"hand": self.hand(theta)}

    def benchmark(self):
        grid = np.linspace(-1.5, 1.5, 3)
        return {"hand": np.array([[x, y] for x in grid for y in grid])}


class RaisingArm(Arm):
    """A motor fault when θ0 > ``above``."""

    def __init__(self, above: float = 0.8):
        self.above = above

    def execute(self, theta):
        if theta[0] > self.above:
            raise RuntimeError(f"motor fault at joint 0 ({theta[0]:.3f} rad)")
        return super().execute(theta)


class HugeArm(Arm):
    """Finite but huge outcomes: the hand scaled by ``scale`` (1e200 overflows LWLR's squares)."""

    def __init__(self, scale: float = 1e200):
        self.scale = scale

    def execute(self, theta):
        with np.errstate(over="ignore"):
            return {"hand": self.hand(theta) * self.scale}


class StringArm(Arm):
    """A sensor that answers in words."""

    def execute(self, theta):
        return {"hand": "out of reach"}


class SlowArm(Arm):
    """``delay`` seconds per movement."""

    def __init__(self, delay: float = 0.01):
        self.delay = delay

    def execute(self, theta):
        time.sleep(self.delay)
        return super().execute(theta)


class EmptyBenchmarkArm(Arm):
    """A benchmark with a type but no goals."""

    def benchmark(self):
        return {"hand": np.zeros((0, 2))}


class HostileArm(Arm):
    """Everything at once, by a hash of θ: NaN with probability ``nan``, a raise with probability ``fail``,
    else the hand times ``scale`` plus an offset of ``offset``; ``delay`` seconds per movement. Every θ
    it is sent is recorded in ``sent``, through ``execute`` and ``execute_batch`` alike."""

    def __init__(self, scale=1.0, offset=0.0, nan=0.0, fail=0.0, delay=0.0, batch=False):
        self.scale, self.offset, self.nan, self.fail, self.delay = scale, offset, nan, fail, delay
        self.sent: list[np.ndarray] = []
        if batch:
            self.execute_batch = lambda thetas: [self.execute(t) for t in np.asarray(thetas)]

    def execute(self, theta):
        self.sent.append(np.array(theta, dtype=float))
        if self.delay:
            time.sleep(self.delay)
        draw = float(np.modf(abs(float(np.sum(np.asarray(theta) * [7919.0, 104729.0]))))[0])
        if draw < self.fail:
            raise RuntimeError("hostile failure")
        if draw > 1 - self.nan:
            return {"hand": np.array([np.nan, 0.0])}
        with np.errstate(over="ignore"):               # overflowing to inf is part of the hostility
            return {"hand": self.hand(theta) * self.scale + self.offset}


class CrashArm(Arm):
    """Ends its process at its ``at``-th movement in that process: ``how`` = "segv" (a segfault), "kill"
    (SIGKILL, as the OOM killer sends), "exit" (``sys.exit(3)`` inside ``execute``)."""

    def __init__(self, how: str = "segv", at: int = 350):
        self.how, self.at, self.count = how, at, 0

    def execute(self, theta):
        self.count += 1
        if self.count >= self.at:
            if self.how == "segv":
                import ctypes
                ctypes.string_at(0)
            elif self.how == "kill":
                import os
                import signal
                os.kill(os.getpid(), signal.SIGKILL)
            else:
                import sys
                sys.exit(3)
        return super().execute(theta)


class ExitingFactory(Arm):
    """A factory that calls ``sys.exit(4)``."""

    def __init__(self):
        import sys
        sys.exit(4)


class RaggedArm(Arm):
    """An outcome that is a ragged list."""

    def execute(self, theta):
        return {"hand": [[float(theta[0])], [1.0, 2.0]]}


class HangingArm(Arm):
    """Never returns once θ0 > ``above`` (a robot that hangs)."""

    def __init__(self, above: float = 0.5):
        self.above = above

    def execute(self, theta):
        while theta[0] > self.above:
            time.sleep(3600)
        return super().execute(theta)
