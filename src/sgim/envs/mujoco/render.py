"""See a movement: render it offscreen as an animated GIF, an MP4 video and a PNG strip of a few frames.

Rendering needs an OpenGL backend without a display: EGL, or OSMesa (``apt-get install libosmesa6``) when EGL
is missing. MuJoCo picks its backend from ``MUJOCO_GL`` when it is first imported; on a Linux machine
without ``DISPLAY``, importing ``sgim.envs.mujoco`` sets it to the first of EGL and OSMesa whose library is
found, unless it is already set.

    >>> from sgim.envs.mujoco import MujocoArm
    >>> from sgim.envs.mujoco.render import render_movement
    >>> arm = MujocoArm()
    >>> render_movement(arm, arm.example("throw"), gif="throw.gif", mp4="throw.mp4")     # doctest: +SKIP

The camera is one of the model's (``camera=``), or a free camera that keeps a body in view (``follow=``: it
looks at the box holding that body and the robot's bodies, and backs off as far as the box needs, never
closer again); an environment's ``follow`` attribute (MujocoArm's: the ball) is the default. MP4 files are
encoded by FFmpeg's H.264 encoder through PyAV (``av``, in the mujoco extra).
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from .environment import MujocoEnvironment


class RenderError(RuntimeError):
    """No offscreen OpenGL context could be made (no EGL or OSMesa library, or a broken driver)."""


def frames(env: MujocoEnvironment, theta: np.ndarray, fps: float = 20.0, width: int = 320, height: int = 240,
           camera: str | int | None = None, follow: str | None = None) -> tuple[list[np.ndarray], np.ndarray]:
    """RGB frames (height, width, 3) of the movement θ every 1/fps seconds, and their times.

    ``camera``: a camera of the model; ``follow``: a body to keep in view with a free camera (default: the
    environment's ``follow`` attribute when no camera is named, else the model's camera "side", else MuJoCo's
    default free camera).
    """
    theta = env.policy_space.check(np.asarray(theta, dtype=float))
    if camera is not None and follow is not None:
        raise ValueError("give a camera or a body to follow, not both")
    model = env.model
    if camera is None and follow is None:
        follow = getattr(env, "follow", None)
    if follow is not None and mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, follow) < 0:
        raise ValueError(f"follow={follow!r}: the model has no body of that name")
    trajectory = env.simulate(theta[None])[0]
    every = max(1, round(1.0 / (fps * model.opt.timestep)))
    steps = np.arange(0, len(trajectory.time), every)
    data = mujoco.MjData(model)
    if follow is None:
        camera = camera if camera is not None else ("side" if mujoco.mj_name2id(
            model, mujoco.mjtObj.mjOBJ_CAMERA, "side") >= 0 else -1)
    try:
        renderer = mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:                     # the GL libraries raise many kinds of errors
        backend = getattr(mujoco, "GLContext", type).__module__.rpartition(".")[2]
        message = " ".join(str(exc).split())
        raise RenderError(f"cannot render offscreen with MuJoCo's {backend!r} OpenGL backend: {message} "
                          f"(MuJoCo chooses it when first imported: set MUJOCO_GL=egl, or osmesa, before importing "
                          f"mujoco; install EGL with apt-get install libegl1 libegl-mesa0, OSMesa with "
                          f"libosmesa6)") from None
    follower = _Follower(model, follow, width / height) if follow is not None else None
    images = []
    try:
        for step in steps:
            data.qpos[:], data.qvel[:] = trajectory.qpos[step], trajectory.qvel[step]
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=follower.camera(data) if follower is not None else camera)
            images.append(renderer.render().copy())
    finally:
        renderer.close()
    return images, trajectory.time[steps]


class _Follower:
    """A free camera looking at the box that holds a body and the robot (every body but the world), backed
    off until the box, seen from the camera's direction, fits the frame; it only ever backs off further, so
    the view does not pump while the body moves."""

    MARGIN = 0.3           # metres of scene kept around the box, in the image plane

    def __init__(self, model: Any, body: str, aspect: float):
        self.body = model.body(body).id
        self.tan = float(np.tan(np.radians(model.vis.global_.fovy) / 2))
        self.aspect = aspect
        self.view = mujoco.MjvCamera()
        self.view.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.view.azimuth, self.view.elevation = model.vis.global_.azimuth, model.vis.global_.elevation
        azimuth, elevation = np.radians(self.view.azimuth), np.radians(self.view.elevation)
        forward = np.array([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth),
                            np.sin(elevation)])
        self.right = np.cross(forward, [0.0, 0.0, 1.0])
        self.right /= np.linalg.norm(self.right)
        self.up = np.cross(self.right, forward)
        self.distance = 0.0

    def camera(self, data: Any) -> Any:
        points = data.xpos[1:]
        centre = (points.min(axis=0) + points.max(axis=0)) / 2
        across = np.abs((points - centre) @ self.right).max() + self.MARGIN
        along = np.abs((points - centre) @ self.up).max() + self.MARGIN
        self.distance = max(self.distance, across / (self.tan * self.aspect), along / self.tan)
        self.view.lookat[:] = centre
        self.view.distance = self.distance
        return self.view


def write_mp4(images: Sequence[np.ndarray], path: str | Path, fps: float) -> None:
    """Encode RGB frames as an H.264 MP4 (through PyAV); an odd width or height loses its last pixel row or
    column (the encoder's 4:2:0 colour needs even sizes)."""
    try:
        import av
    except ModuleNotFoundError:
        raise ModuleNotFoundError("MP4 output needs PyAV: pip install 'sgim[mujoco]'", name="av") from None
    height, width = (images[0].shape[0] // 2) * 2, (images[0].shape[1] // 2) * 2
    with av.open(str(path), "w") as container:
        stream = container.add_stream("libx264" if "libx264" in av.codecs_available else "mpeg4",
                                      rate=Fraction(fps).limit_denominator(1000))
        stream.width, stream.height, stream.pix_fmt = width, height, "yuv420p"
        for image in images:
            for packet in stream.encode(av.VideoFrame.from_ndarray(
                    np.ascontiguousarray(image[:height, :width]), format="rgb24")):
                container.mux(packet)
        for packet in stream.encode():
            container.mux(packet)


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
                    strip: str | Path | None = None, mp4: str | Path | None = None, fps: float = 20.0,
                    width: int = 320, height: int = 240, strip_frames: int = 6, camera: str | int | None = None,
                    follow: str | None = None) -> dict[str, Any]:
    """Render the movement θ of ``env`` offscreen; write an animated GIF, a PNG strip and/or an MP4.

    Returns the paths written, the number of frames and the outcomes of the movement.
    """
    from PIL import Image

    if gif is None and strip is None and mp4 is None:
        raise ValueError("render_movement: give gif=..., strip=... and/or mp4=...")
    images, times = frames(env, theta, fps=fps, width=width, height=height, camera=camera, follow=follow)
    written = {}
    for key, path in (("gif", gif), ("strip", strip), ("mp4", mp4)):
        if path is not None:
            Path(path).parent.mkdir(parents=True, exist_ok=True)
            written[key] = str(path)
    if gif is not None:
        pictures = [Image.fromarray(image) for image in images]
        pictures[0].save(gif, save_all=True, append_images=pictures[1:], duration=round(1000 / fps), loop=0)
    if strip is not None:
        strip_image(images, times, strip_frames).save(strip)
    if mp4 is not None:
        write_mp4(images, mp4, fps)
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
                   fps: float, width: int, height: int, strip_frames: int, camera: str | None,
                   mp4: Path | None = None, follow: str | None = None) -> dict[str, Any]:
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
    return render_movement(environment, policy, gif=gif, strip=strip, mp4=mp4, fps=fps, width=width,
                           height=height, strip_frames=strip_frames, camera=camera, follow=follow)
