"""One recorded movement of a MujocoEnvironment, and what an outcome function can read of it.

The rollout records, after every simulation step, the full physics state, the sensors and the controls.
Everything else is recomputed from those on first use, so that an outcome needs no edit of the model:

    trajectory.body("puck")[-1]                  # where the puck ended (world x, y, z)
    trajectory.site("palm")                      # the palm at every step, (steps, 3)
    trajectory.touching("ball", "shelf").any()   # did the ball touch the shelf?
    trajectory.contacts("ball")                  # every contact of the ball: step, geoms, normal force

Positions come from forward kinematics of the recorded qpos (about 3 ms per 1250-step movement of
MujocoArm); contacts from MuJoCo's collision detection and constraint solver at the recorded states (about
11 ms: as much as the movement itself). Sensors in the model (``sensor(name)``) cost nothing extra; an
environment that needs speed reads those.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

_FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS.value
_WIDTH = {mujoco.mjtJoint.mjJNT_FREE.value: (7, 6), mujoco.mjtJoint.mjJNT_BALL.value: (4, 3)}


@dataclass(frozen=True)
class Contacts:
    """Contacts of a movement, one row per (step, contact): ``step`` (int), ``time`` (s), ``geom1`` and
    ``geom2`` (geom names; a geom without a name is ``"geom <id>"``), ``force`` (normal force, N, ≥ 0: a
    contact whose bodies are already parting can carry none)."""

    step: np.ndarray
    time: np.ndarray
    geom1: np.ndarray
    geom2: np.ndarray
    force: np.ndarray

    def __len__(self) -> int:
        return len(self.step)


class Trajectory:
    """One recorded movement: the state after every simulation step.

    ``time`` (steps,), ``qpos`` (steps, nq), ``qvel`` (steps, nv), ``sensordata`` (steps, nsensordata),
    ``ctrl`` (steps, nu) the controls applied, ``releases`` the time each ``Release`` switched its equality
    off (by equality name), and ``model`` the ``MjModel`` (for names and sizes).
    """

    def __init__(self, model: Any, state: np.ndarray, offsets: dict[int, int], sensordata: np.ndarray,
                 ctrl: np.ndarray, eq_active: np.ndarray | None, releases: dict[str, float]):
        self.model, self.sensordata, self.ctrl, self.releases = model, sensordata, ctrl, releases
        self._state, self._eq_active = state, eq_active
        at = offsets[mujoco.mjtState.mjSTATE_TIME.value]
        self.time = state[:, at]
        at = offsets[mujoco.mjtState.mjSTATE_QPOS.value]
        self.qpos = state[:, at:at + model.nq]
        at = offsets[mujoco.mjtState.mjSTATE_QVEL.value]
        self.qvel = state[:, at:at + model.nv]
        self._positions: tuple[np.ndarray, np.ndarray] | None = None
        self._contacts: Contacts | None = None

    def __len__(self) -> int:
        return len(self.time)

    # -- what the model records ---------------------------------------------------------------------------

    def sensor(self, name: str) -> np.ndarray:
        """The readings of sensor ``name``, (steps, its dimension)."""
        sensor = self.model.sensor(name)
        return self.sensordata[:, sensor.adr[0]:sensor.adr[0] + sensor.dim[0]]

    def joint(self, name: str) -> np.ndarray:
        """The qpos entries of joint ``name``, (steps, 7 for a free joint, 4 ball, 1 hinge or slide)."""
        joint = self.model.joint(name)
        width = _WIDTH.get(joint.type[0], (1, 1))[0]
        return self.qpos[:, joint.qposadr[0]:joint.qposadr[0] + width]

    def joint_velocity(self, name: str) -> np.ndarray:
        """The qvel entries of joint ``name``, (steps, 6 for a free joint, 3 ball, 1 hinge or slide)."""
        joint = self.model.joint(name)
        width = _WIDTH.get(joint.type[0], (1, 1))[1]
        return self.qvel[:, joint.dofadr[0]:joint.dofadr[0] + width]

    def step_at(self, t: float) -> int:
        """The first step whose time is at least ``t`` (the last step when ``t`` is past the end)."""
        return min(int(np.searchsorted(self.time, t - 1e-12)), len(self.time) - 1)

    # -- recomputed on first use ----------------------------------------------------------------------------

    def body(self, name: str) -> np.ndarray:
        """World position of body ``name``'s frame at every step, (steps, 3)."""
        return self._kinematics()[0][:, self.model.body(name).id]

    def site(self, name: str) -> np.ndarray:
        """World position of site ``name`` at every step, (steps, 3)."""
        return self._kinematics()[1][:, self.model.site(name).id]

    def contacts(self, first: str | None = None, second: str | None = None) -> Contacts:
        """The contacts at every step, or only those between ``first`` and ``second`` (either order).

        A name is a geom's, or a body's (meaning any of its own geoms); ``second`` None means anything.
        Each row is a contact MuJoCo's collision detection finds at the recorded state, with the normal force
        its constraint solver gives there (at the controls of the step that follows).
        """
        everything = self._all_contacts()
        if first is None:
            return everything
        a = self._geoms(first)
        keep = np.isin(everything.geom1, a) | np.isin(everything.geom2, a)
        if second is not None:
            b = self._geoms(second)
            keep = ((np.isin(everything.geom1, a) & np.isin(everything.geom2, b))
                    | (np.isin(everything.geom1, b) & np.isin(everything.geom2, a)))
        return Contacts(*(column[keep] for column in (everything.step, everything.time, everything.geom1,
                                                       everything.geom2, everything.force)))

    def touching(self, first: str, second: str | None = None) -> np.ndarray:
        """At every step, whether ``first`` touches ``second`` (anything, if None): a bool array (steps,)."""
        touching = np.zeros(len(self), dtype=bool)
        touching[self.contacts(first, second).step] = True
        return touching

    # -- the recomputation ----------------------------------------------------------------------------------

    def _geoms(self, name: str) -> np.ndarray:
        """Names of the geoms ``name`` stands for: the geom of that name, and the geoms of the body of that name."""
        m = self.model
        found = []
        geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)
        if geom >= 0:
            found.append(geom)
        body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
        if body >= 0:
            found.extend(np.flatnonzero(m.geom_bodyid == body).tolist())
        if geom < 0 and body < 0:
            raise KeyError(f"the model has no geom or body named {name!r}")
        return np.array([_geom_name(m, g) for g in found], dtype=object)

    def _set(self, data: Any, step: int) -> None:
        """The recorded state of ``step``, with the controls of the step that follows it."""
        mujoco.mj_setState(self.model, data, self._state[step], _FULL)
        following = min(step + 1, len(self) - 1)
        data.ctrl[:] = self.ctrl[following]
        if self._eq_active is not None:
            data.eq_active[:] = self._eq_active[following]

    def _kinematics(self) -> tuple[np.ndarray, np.ndarray]:
        if self._positions is None:
            m, data = self.model, mujoco.MjData(self.model)
            bodies, sites = np.empty((len(self), m.nbody, 3)), np.empty((len(self), m.nsite, 3))
            for step in range(len(self)):
                mujoco.mj_setState(m, data, self._state[step], _FULL)
                mujoco.mj_kinematics(m, data)
                bodies[step], sites[step] = data.xpos, data.site_xpos
            self._positions = (bodies, sites)
        return self._positions

    def _all_contacts(self) -> Contacts:
        if self._contacts is None:
            m, data = self.model, mujoco.MjData(self.model)
            rows: list[tuple[int, int, int, float]] = []
            wrench = np.zeros(6)
            for step in range(len(self)):
                self._set(data, step)
                mujoco.mj_fwdPosition(m, data)            # kinematics and collision detection
                if not data.ncon:
                    continue
                mujoco.mj_fwdVelocity(m, data)            # the rest of mj_forward: the forces need the solver
                mujoco.mj_fwdActuation(m, data)
                mujoco.mj_fwdAcceleration(m, data)
                mujoco.mj_fwdConstraint(m, data)
                for i in range(data.ncon):
                    mujoco.mj_contactForce(m, data, i, wrench)
                    contact = data.contact[i]
                    rows.append((step, int(contact.geom1), int(contact.geom2), float(wrench[0])))
            steps = np.array([r[0] for r in rows], dtype=int)
            self._contacts = Contacts(steps, self.time[steps],
                                      np.array([_geom_name(m, r[1]) for r in rows], dtype=object),
                                      np.array([_geom_name(m, r[2]) for r in rows], dtype=object),
                                      np.array([r[3] for r in rows], dtype=float))
        return self._contacts


def _geom_name(model: Any, geom: int) -> str:
    if geom < 0:                                          # a contact of a flex element, not of a geom
        return "flex"
    return mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, geom) or f"geom {geom}"
