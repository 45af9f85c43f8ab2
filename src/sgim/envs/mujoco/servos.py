"""Position servos for models driven by other actuators (most published models use torque motors).

A ``MujocoEnvironment`` sends θ's targets to position servos: ``<position joint=...>`` actuators, whose
force is ``kp·(target − q) − kv·q̇`` within a force range. A model whose actuators are motors (``<motor>``:
the control is a torque), velocity servos or anything else is refused with one line naming them; this
module converts such a model:

    >>> from sgim.envs.mujoco import MujocoEnvironment, position_servos
    >>> pusher = position_servos("pusher.xml", kp=50.0)      # doctest: +SKIP
    >>> env = MujocoEnvironment(pusher, outcomes)              # doctest: +SKIP

Each converted actuator becomes a position servo on its joint with gain ``kp``, damping ratio
``dampratio`` (1: critically damped), control range the joint's range, and force limits ``forcerange``,
by default the strength the actuator had as a motor (``|gear|`` times its largest control), so that the
robot is no stronger than its authors made it. Position servos already in the model are left as they are.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

_FILTERS = (mujoco.mjtDyn.mjDYN_NONE.value, mujoco.mjtDyn.mjDYN_FILTER.value, mujoco.mjtDyn.mjDYN_FILTEREXACT.value)


class ServoError(ValueError):
    """A model's actuators cannot be converted to position servos (no joint range, bad gains)."""


def actuator_kind(model: Any, i: int) -> str:
    """What actuator ``i`` of an ``MjModel`` is: "position" (a position servo), "motor", "velocity",
    "integrated velocity", "muscle" or "general"."""
    gain, bias, dyn = model.actuator_gaintype[i], model.actuator_biastype[i], model.actuator_dyntype[i]
    kp, bias_prm = model.actuator_gainprm[i, 0], model.actuator_biasprm[i]
    if gain == mujoco.mjtGain.mjGAIN_MUSCLE.value or dyn == mujoco.mjtDyn.mjDYN_MUSCLE.value:
        return "muscle"
    if dyn == mujoco.mjtDyn.mjDYN_INTEGRATOR.value:
        return "integrated velocity"
    if gain != mujoco.mjtGain.mjGAIN_FIXED.value or dyn not in _FILTERS:
        return "general"
    if bias == mujoco.mjtBias.mjBIAS_NONE.value:
        return "motor"
    if bias == mujoco.mjtBias.mjBIAS_AFFINE.value and bias_prm[0] == 0:
        if kp > 0 and bias_prm[1] == -kp:
            return "position"
        if bias_prm[1] == 0 and bias_prm[2] == -kp:
            return "velocity"
    return "general"


def read_mjcf(model: str | os.PathLike, from_string: Callable[[str], Any], from_file: Callable[[str], Any],
              error: type[ValueError]) -> Any:
    """``from_string`` of an MJCF string or ``from_file`` of a path to one, as MuJoCo parses it (into an
    ``MjSpec`` or an ``MjModel``); ``error`` naming the file (or "MJCF string") and MuJoCo's message, in one line,
    when it does not load."""
    text = str(model)
    xml = text.lstrip().startswith("<")
    try:
        if xml:
            return from_string(text)
        if not Path(text).is_file():
            raise error(f"MJCF model {text!r}: no such file")
        return from_file(text)
    except ValueError as exc:
        if isinstance(exc, error):
            raise
        where = "MJCF string" if xml else f"MJCF model {text!r}"
        raise error(f"{where} does not load: {' '.join(str(exc).split())}") from None


def _spec(model: str | os.PathLike | Any) -> Any:
    if isinstance(model, mujoco.MjSpec):
        return model.copy()
    return read_mjcf(model, mujoco.MjSpec.from_string, mujoco.MjSpec.from_file, ServoError)


def _per_actuator(value: Any, n: int, label: str) -> np.ndarray:
    try:
        array = np.broadcast_to(np.asarray(value, dtype=float), (n,))
    except (TypeError, ValueError):
        array = None
    if array is None or not np.all(np.isfinite(array)) or np.any(array <= 0):
        raise ServoError(f"{label} must be one positive number or one per converted actuator ({n}), got {value!r}")
    return array


def position_servos(model: str | os.PathLike | Any, kp: float | Sequence[float], dampratio: float = 1.0,
                    forcerange: float | Sequence[float] | None = None,
                    ctrlrange: dict[str, tuple[float, float]] | None = None) -> Any:
    """An ``MjSpec`` of ``model`` whose non-position actuators are position servos on their joints.

    Args:
        model: path to an MJCF file, an MJCF string, or an ``MjSpec`` (copied, not changed).
        kp: servo gain (N·m/rad, N/m for slides), one value or one per converted actuator (model order).
        dampratio: damping ratio of each converted servo (1: critically damped).
        forcerange: largest force of each converted servo (one value or one per converted actuator);
            default its strength as it was: ``|gear|`` × its largest control magnitude, or its own force
            range; unlimited when it had neither.
        ctrlrange: actuator name (``"#i"`` for the i-th when it has none) → (low, high) targets, for an
            actuator whose joint has no range.

    ``ServoError`` (one line) when an actuator does not act on a hinge or slide joint, or its joint has no
    range and none is given. Pass the result to ``MujocoEnvironment`` (or ``.compile()`` it).
    """
    spec = _spec(model)
    compiled = spec.compile()
    todo = [i for i in range(compiled.nu) if actuator_kind(compiled, i) != "position"]
    names = [mujoco.mj_id2name(compiled, mujoco.mjtObj.mjOBJ_ACTUATOR, i) or f"#{i}" for i in todo]
    gains = _per_actuator(kp, len(todo), "kp")
    if not (np.isfinite(dampratio) and dampratio > 0):
        raise ServoError(f"dampratio must be a positive number, got {dampratio!r}")
    limits = None if forcerange is None else _per_actuator(forcerange, len(todo), "forcerange")
    ctrlrange = dict(ctrlrange or {})
    unknown = set(ctrlrange) - set(names)
    if unknown:
        raise ServoError(f"ctrlrange names {sorted(unknown)}, which are not actuators converted here ({names})")
    for slot, (i, name) in enumerate(zip(todo, names, strict=True)):
        joint = compiled.actuator_trnid[i, 0]
        if (compiled.actuator_trntype[i] != mujoco.mjtTrn.mjTRN_JOINT.value
                or compiled.jnt_type[joint] not in (mujoco.mjtJoint.mjJNT_HINGE.value,
                                                    mujoco.mjtJoint.mjJNT_SLIDE.value)):
            raise ServoError(f"actuator {name!r} does not act on a hinge or slide joint: it cannot become a "
                             f"position servo")
        if name in ctrlrange:
            low, high = map(float, ctrlrange[name])
        elif compiled.jnt_limited[joint]:
            low, high = compiled.jnt_range[joint]
        else:
            joint_name = mujoco.mj_id2name(compiled, mujoco.mjtObj.mjOBJ_JOINT, joint)
            raise ServoError(f"actuator {name!r}: its joint {joint_name!r} has no range; give "
                             f"ctrlrange={{{name!r}: (low, high)}}")
        strength = limits[slot] if limits is not None else _strength(compiled, i)
        actuator = spec.actuators[i]
        actuator.set_to_position(kp=float(gains[slot]), dampratio=float(dampratio))
        actuator.dyntype = mujoco.mjtDyn.mjDYN_NONE
        actuator.gear = np.array([1.0, 0, 0, 0, 0, 0])
        actuator.ctrllimited, actuator.ctrlrange = True, np.array([low, high])
        if np.isfinite(strength):
            actuator.forcelimited, actuator.forcerange = True, np.array([-strength, strength])
        else:
            actuator.forcelimited = False
    return spec


def _strength(model: Any, i: int) -> float:
    """The largest force actuator ``i`` could apply as it was (inf when unlimited)."""
    if model.actuator_forcelimited[i]:
        return float(np.abs(model.actuator_forcerange[i]).max())
    if model.actuator_ctrllimited[i] and actuator_kind(model, i) == "motor":
        return float(abs(model.actuator_gear[i, 0]) * np.abs(model.actuator_ctrlrange[i]).max())
    return float("inf")
