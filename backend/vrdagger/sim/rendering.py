"""Offscreen rendering of a scene's cameras: cheap images for policies, EGL on headless servers."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco's first import, as in vrdagger.sim.env

import mujoco  # noqa: E402


def offscreen_renderer(model: mujoco.MjModel, size: tuple[int, int]) -> mujoco.Renderer:
    """A (height, width) offscreen renderer without shadows, reflections or skybox (cheap policy images)."""
    _ensure_offscreen_gl()
    renderer = mujoco.Renderer(model, height=size[0], width=size[1])
    flags = renderer.scene.flags
    flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
    flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
    flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = 0
    return renderer


def _ensure_offscreen_gl() -> None:
    """Use EGL when mujoco was imported before MUJOCO_GL was set and there is no display (headless servers)."""
    from mujoco.rendering.classic import gl_context

    if getattr(gl_context, "_MUJOCO_GL", "x") == "" and not os.environ.get("DISPLAY"):
        os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
        from mujoco.egl import GLContext

        gl_context.GLContext = GLContext
        gl_context._MUJOCO_GL = "egl"
