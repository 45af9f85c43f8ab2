"""See a movement: render it offscreen as an animated GIF and a PNG strip of a few frames.

Rendering needs an OpenGL backend without a display: EGL, or OSMesa (``apt-get install libosmesa6``) when EGL
is missing. MuJoCo picks its backend from ``MUJOCO_GL`` when it is first imported; on a Linux machine
without ``DISPLAY``, importing ``sgim.envs.mujoco`` sets it to the first of EGL and OSMesa whose library is
found, unless it is already set.

    >>> from sgim.envs.mujoco import MujocoArm
    >>> from sgim.envs.mujoco.render import render_movement
    >>> arm = MujocoArm()
    >>> render_movement(arm, arm.example("throw"), gif="throw.gif", strip="throw.png")   # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from .environment import MujocoEnvironment


class RenderError(RuntimeError):
    """No offscreen OpenGL context could be made (no EGL or OSMesa library, or a broken driver)."""


def frames(env: MujocoEnvironment, theta: np.ndarray, fps: float = 20.0, width: int = 320, height: int = 240,
           camera: str | int | None = None) -> tuple[list[np.ndarray], np.ndarray]:
    """RGB frames (height, width, 3) of the movement θ every 1/fps seconds, and their times."""
    theta = env.policy_space.check(np.asarray(theta, dtype=float))
    trajectory = env.simulate(theta[None])[0]
    every = max(1, round(1.0 / (fps * env.model.opt.timestep)))
    steps = np.arange(0, len(trajectory.time), every)
    data = mujoco.MjData(env.model)
    camera = camera if camera is not None else ("side" if mujoco.mj_name2id(
        env.model, mujoco.mjtObj.mjOBJ_CAMERA, "side") >= 0 else -1)
    try:
        renderer = mujoco.Renderer(env.model, height=height, width=width)
    except Exception as exc:                     # the GL libraries raise many kinds of errors
        backend = getattr(mujoco, "GLContext", type).__module__.rpartition(".")[2]
        message = " ".join(str(exc).split())
        raise RenderError(f"cannot render offscreen with MuJoCo's {backend!r} OpenGL backend: {message} "
                          f"(MuJoCo chooses it when first imported: set MUJOCO_GL=egl, or osmesa, before importing "
                          f"mujoco; install EGL with apt-get install libegl1 libegl-mesa0, OSMesa with "
                          f"libosmesa6)") from None
    images = []
    try:
        for step in steps:
            data.qpos[:], data.qvel[:] = trajectory.qpos[step], trajectory.qvel[step]
            mujoco.mj_forward(env.model, data)
            renderer.update_scene(data, camera=camera)
            images.append(renderer.render().copy())
    finally:
        renderer.close()
    return images, trajectory.time[steps]


def strip_image(images: Sequence[np.ndarray], times: Sequence[float], count: int = 6) -> Any:
    """A PIL image of ``count`` evenly spaced frames side by side, each labelled with its time."""
    from PIL import Image, ImageDraw

    picks = np.unique(np.linspace(0, len(images) - 1, min(count, len(images))).round().astype(int))
    height, width = images[0].shape[:2]
    strip = Image.new("RGB", (width * len(picks), height), "white")
    for slot, i in enumerate(picks):
        frame = Image.fromarray(images[i])
        ImageDraw.Draw(frame).text((6, 4), f"t = {times[i]:.2f} s", fill=(0, 0, 0))
        strip.paste(frame, (slot * width, 0))
    return strip


def render_movement(env: MujocoEnvironment, theta: np.ndarray, gif: str | Path | None = None,
                    strip: str | Path | None = None, fps: float = 20.0, width: int = 320, height: int = 240,
                    strip_frames: int = 6, camera: str | int | None = None) -> dict[str, Any]:
    """Render the movement θ of ``env`` offscreen; write an animated GIF and/or a PNG strip.

    Returns the paths written, the number of frames and the outcomes of the movement.
    """
    from PIL import Image

    if gif is None and strip is None:
        raise ValueError("render_movement: give gif=... and/or strip=...")
    images, times = frames(env, theta, fps=fps, width=width, height=height, camera=camera)
    written = {}
    if gif is not None:
        pictures = [Image.fromarray(image) for image in images]
        Path(gif).parent.mkdir(parents=True, exist_ok=True)
        pictures[0].save(gif, save_all=True, append_images=pictures[1:], duration=round(1000 / fps), loop=0)
        written["gif"] = str(gif)
    if strip is not None:
        Path(strip).parent.mkdir(parents=True, exist_ok=True)
        strip_image(images, times, strip_frames).save(strip)
        written["strip"] = str(strip)
    return {**written, "frames": len(images), "outcomes": env.execute(np.asarray(theta, dtype=float))}


def parse_theta(text: str, dim: int) -> np.ndarray:
    """A policy from comma-separated numbers; ``ValueError`` unless it has ``dim`` finite values in [-1, 1]."""
    try:
        theta = np.array([float(part) for part in text.split(",")])
    except ValueError:
        raise ValueError(f"--theta {text!r}: expected {dim} comma-separated numbers in [-1, 1]") from None
    if theta.shape != (dim,) or not np.all(np.isfinite(theta)) or np.abs(theta).max() > 1:
        raise ValueError(f"--theta: expected {dim} finite numbers in [-1, 1], got {len(theta)}: {text!r}")
    return theta


def render_command(environment: Any, example: str | None, theta: str | None, gif: Path, strip: Path | None,
                   fps: float, width: int, height: int, strip_frames: int, camera: str | None) -> dict[str, Any]:
    """What ``sgim render`` does: the movement (``example`` of a MujocoArm, or ``theta``) rendered to files."""
    if (example is None) == (theta is None):
        raise ValueError("give exactly one of --example (throw, place, reach, still) and --theta")
    if not isinstance(environment, MujocoEnvironment):
        raise ValueError(f"sgim render draws MuJoCo environments, got {type(environment).__name__}")
    if example is not None:
        if not hasattr(environment, "example"):
            raise ValueError(f"--example needs an environment with examples (MujocoArm); give --theta for "
                             f"{type(environment).__name__}")
        policy = environment.example(example)
    else:
        policy = parse_theta(theta, environment.policy_space.dim)
    return render_movement(environment, policy, gif=gif, strip=strip, fps=fps, width=width, height=height,
                           strip_frames=strip_frames, camera=camera)
