"""The pybullet world of one map: one textured ground quad, object meshes, the robot.

Built once per env; reset moves bodies and never rebuilds (rebuilding leaks
memory in the EGL plugin). Rendering uses pybullet's EGL plugin in its
projective-texture mode by default: uv = (P V x).xy / w with V = identity and a
P that maps the texture's world square onto [0, 1]^2, so the whole baked map is
one texture lookup and no shadow map is drawn. TinyRenderer (CPU) is the named
fallback; it samples the quad's own uv, laid out to match.
"""

from __future__ import annotations

import logging
import math
import os
import pkgutil
import subprocess
import sys
import tempfile
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import pybullet as p
from pybullet_utils import bullet_client

from driving.sim.camera import CameraParams, projection_matrix, view_matrix
from driving.sim.textures import GroundTexture, bake_ground_texture
from driving.world.map import Map

log = logging.getLogger(__name__)
MESHES = Path(__file__).parent / "meshes"
BACKENDS = ("egl", "tiny")

OBJECT_LOOK = {  # mesh file, RGBA
    "duckie": ("duckie.obj", (1.0, 0.85, 0.0, 1.0)),
    "cone": ("cone.obj", (1.0, 0.45, 0.05, 1.0)),
    "barrier": ("barrier.obj", (0.9, 0.2, 0.15, 1.0)),
    "duckiebot": ("duckiebot.obj", (0.12, 0.12, 0.16, 1.0)),
    "sign": ("sign.obj", (0.9, 0.9, 0.9, 1.0)),
    "tree": ("tree.obj", (0.15, 0.45, 0.15, 1.0)),
    "trafficlight": ("sign.obj", (0.2, 0.2, 0.2, 1.0)),
}
BLOCK_COLOURS = {"house": (0.75, 0.35, 0.25, 1.0), "bus": (0.95, 0.75, 0.1, 1.0),
                 "truck": (0.3, 0.4, 0.75, 1.0), "building": (0.6, 0.6, 0.65, 1.0),
                 "wall": (0.8, 0.8, 0.8, 1.0)}


@dataclass(frozen=True)
class RenderParams:
    backend: str = "egl"
    """egl (default; GPU EGL where present, Mesa llvmpipe on a CPU) or tiny (TinyRenderer)."""
    fallback: str = "none"
    """What to do when EGL cannot load: none (raise) or tiny (log once and use TinyRenderer)."""
    px_per_tile: int = 160
    """Ground texture resolution."""
    sky_color: tuple[float, float, float] | None = (0.45, 0.82, 1.0)
    """Background colour (RGB in [0, 1]); None keeps the renderer's own."""
    light_direction: tuple[float, float, float] = (0.3, 0.2, 1.0)
    ambient: float = 0.6
    diffuse: float = 0.5
    specular: float = 0.05
    render_native: bool = False
    """Render at the native 480 x 640 and resize (slow), instead of rendering at the observation size."""


_EGL_STATUS: dict[str, str] = {}


@contextmanager
def _quiet_stdout():
    """The EGL plugin prints its device report from C; keep it out of our logs."""
    sys.stdout.flush()
    fd = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        yield
    finally:
        os.dup2(fd, 1)
        os.close(fd)
        os.close(devnull)


_PROBE = r"""
import pkgutil, pybullet as p
c = p.connect(p.DIRECT)
p.loadPlugin(pkgutil.get_loader('eglRenderer').get_filename(), '_eglRendererPlugin')
p.getCameraImage(8, 8, renderer=p.ER_BULLET_HARDWARE_OPENGL)
print('EGL_OK')
"""


def egl_available() -> tuple[bool, str]:
    """Probe EGL in a subprocess (loadPlugin calls exit(1) where no EGL exists)."""
    if "result" not in _EGL_STATUS:
        cached = os.environ.get("DUCKDRIVE_EGL_PROBE")
        if cached in ("ok", "failed"):
            _EGL_STATUS["result"] = cached
            _EGL_STATUS["why"] = os.environ.get("DUCKDRIVE_EGL_WHY", "")
        else:
            try:
                r = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True,
                                   text=True, timeout=60)
                ok = "EGL_OK" in r.stdout
                why = "" if ok else (r.stderr.strip().splitlines() or [f"exit code {r.returncode}"])[-1]
            except (OSError, subprocess.TimeoutExpired) as e:
                ok, why = False, str(e)
            _EGL_STATUS["result"] = "ok" if ok else "failed"
            _EGL_STATUS["why"] = why
            # Children (vector envs) inherit the answer instead of probing again.
            os.environ["DUCKDRIVE_EGL_PROBE"] = _EGL_STATUS["result"]
            os.environ["DUCKDRIVE_EGL_WHY"] = why
    return _EGL_STATUS["result"] == "ok", _EGL_STATUS.get("why", "")


def resolve_backend(backend: str, fallback: str) -> str:
    if backend not in BACKENDS:
        raise ValueError(f"render.backend: unknown backend {backend!r} (use one of {BACKENDS})")
    if fallback not in ("none", "tiny"):
        raise ValueError(f"render.fallback: must be 'none' or 'tiny', got {fallback!r}")
    if backend == "tiny":
        return "tiny"
    ok, why = egl_available()
    if ok:
        return "egl"
    msg = (f"pybullet's EGL renderer could not load ({why or 'no EGL display'}). On Debian/Ubuntu "
           "install libegl1 libegl-mesa0 libgl1-mesa-dri (CPU) or the NVIDIA driver's EGL (GPU).")
    if fallback == "tiny":
        if not _EGL_STATUS.get("warned"):
            log.warning("%s Falling back to TinyRenderer (render.fallback=tiny); it looks "
                        "different: train and evaluate with the same backend.", msg)
            _EGL_STATUS["warned"] = "1"
        return "tiny"
    raise RuntimeError(msg + " Or set render.backend=tiny, or render.fallback=tiny.")


class Scene:
    """One map's pybullet world and its camera renderer."""

    def __init__(self, m: Map, render: RenderParams, camera: CameraParams, width: int,
                 height: int, robot_height: float = 0.12):
        self.map, self.params, self.camera = m, render, camera
        self.width, self.height = width, height
        self.backend = resolve_backend(render.backend, render.fallback)
        self.client = bullet_client.BulletClient(connection_mode=p.DIRECT)
        self._plugin = -1
        if self.backend == "egl":
            with _quiet_stdout():
                self._plugin = self.client.loadPlugin(
                    pkgutil.get_loader("eglRenderer").get_filename(), "_eglRendererPlugin")
            if self._plugin < 0:
                raise RuntimeError("pybullet EGL plugin failed to load in this process")
        self.ground: GroundTexture = bake_ground_texture(m, render.px_per_tile)
        self._tmp = tempfile.TemporaryDirectory(prefix="duckdrive_")
        self._build_ground()
        self.object_ids = [self._add_object(o) for o in m.objects]
        self.robot_id = self._add_mesh("duckiebot.obj", (0.12, 0.12, 0.16, 1.0), robot_height)
        rw, rh = (camera.native_width, camera.native_height) if render.render_native else (width, height)
        self._render_size = (rw, rh)
        self._proj = projection_matrix(self.client, rw, rh, camera)
        L, x0, y0 = self.ground.extent, self.ground.x0, self.ground.y0
        self._ptex_view = [1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 1.0]
        self._ptex_proj = [1 / L, 0, 0, 0, 0, -1 / L, 0, 0, 0, 0, 1, 0, -x0 / L, 1 + y0 / L, 0, 1]
        sky = render.sky_color
        self._sky = None if sky is None else np.array([int(255 * c) for c in sky], np.uint8)

    def _build_ground(self) -> None:
        c = self.client
        L = self.ground.extent
        vs = c.createVisualShape(p.GEOM_MESH, fileName=str(MESHES / "quad.obj"), meshScale=[L, L, 1])
        # The ground is the first body, so the texture cannot land on another one.
        self.ground_id = c.createMultiBody(0, -1, vs, basePosition=[self.ground.x0, self.ground.y0, 0])
        png = Path(self._tmp.name) / "ground.png"
        cv2.imwrite(str(png), cv2.cvtColor(self.ground.image, cv2.COLOR_RGB2BGR))
        tex = c.loadTexture(str(png))
        c.changeVisualShape(self.ground_id, -1, textureUniqueId=tex, rgbaColor=[1, 1, 1, 1])

    def _add_mesh(self, mesh: str, rgba, h: float, scale=None) -> int:
        scale = scale or [h, h, h]
        vs = self.client.createVisualShape(p.GEOM_MESH, fileName=str(MESHES / mesh),
                                           meshScale=scale, rgbaColor=list(rgba))
        return self.client.createMultiBody(0, -1, vs, basePosition=[0, 0, -10])

    def _add_object(self, o) -> int:
        kind = o.base_kind
        if kind in OBJECT_LOOK:
            mesh, rgba = OBJECT_LOOK[kind]
            body = self._add_mesh(mesh, rgba, o.height)
        elif kind in ("floor_tag", "tag"):
            body = self._add_mesh("block.obj", (0.1, 0.1, 0.1, 1.0), 0.002, [0.08, 0.08, 0.002])
        else:
            fl, fw = o.footprint
            body = self._add_mesh("block.obj", BLOCK_COLOURS.get(kind, (0.6, 0.6, 0.6, 1.0)),
                                  o.height, [fl, fw, o.height])
        self.move(body, o.x, o.y, o.heading)
        return body

    def move(self, body: int, x: float, y: float, heading: float, z: float = 0.0) -> None:
        q = self.client.getQuaternionFromEuler([0, 0, heading])
        self.client.resetBasePositionAndOrientation(body, [x, y, z], q)

    def render_camera(self, x: float, y: float, heading: float) -> np.ndarray:
        """H x W x 3 uint8 RGB image from the robot's camera."""
        c = self.client
        rw, rh = self._render_size
        view = view_matrix(c, x, y, heading, self.camera)
        common = dict(shadow=0, lightDirection=list(self.params.light_direction),
                      lightAmbientCoeff=self.params.ambient, lightDiffuseCoeff=self.params.diffuse,
                      lightSpecularCoeff=self.params.specular)
        if self.backend == "egl":
            _, _, rgba, depth, _ = c.getCameraImage(
                rw, rh, view, self._proj, renderer=p.ER_BULLET_HARDWARE_OPENGL,
                flags=p.ER_USE_PROJECTIVE_TEXTURE | p.ER_NO_SEGMENTATION_MASK,
                projectiveTextureView=self._ptex_view, projectiveTextureProj=self._ptex_proj,
                **common)
        else:
            _, _, rgba, depth, _ = c.getCameraImage(
                rw, rh, view, self._proj, renderer=p.ER_TINY_RENDERER,
                flags=p.ER_NO_SEGMENTATION_MASK, **common)
        rgba = np.asarray(rgba, dtype=np.uint8).reshape(rh, rw, 4)
        img = cv2.cvtColor(rgba, cv2.COLOR_RGBA2RGB)
        if self._sky is not None:
            depth = np.asarray(depth, dtype=np.float32).reshape(rh, rw)
            img[depth >= 0.99999] = self._sky
        if (rw, rh) != (self.width, self.height):
            img = cv2.resize(img, (self.width, self.height), interpolation=cv2.INTER_AREA)
        return img

    def close(self) -> None:
        if getattr(self, "client", None) is not None:
            try:
                if self._plugin >= 0:
                    self.client.unloadPlugin(self._plugin)
                self.client.disconnect()
            except p.error:
                pass
            self.client = None
        if getattr(self, "_tmp", None) is not None:
            self._tmp.cleanup()
            self._tmp = None

    def __del__(self):
        self.close()


def heading_quaternion(heading: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, math.sin(heading / 2), math.cos(heading / 2))
