"""The pybullet world of one map: ground pieces, object meshes, the robot.

Reset moves bodies and never rebuilds; `Scene.load_map` lays the same scene out
for another map. All scenes of a process live in the one shared pybullet client
of driving/sim/client.py, each as a group of bodies that is staged at the origin
before its camera renders (so a pose gives the same pixels in any env) and
parked out of sight otherwise. Every body is taken from the process's pool of
free bodies by look (mesh, scale, colour, or ground texture and size) and given
back when a map or the scene is done with it: pybullet's EGL plugin frees no
texture or graphics instance, so what a process has built is what it keeps, and
with the ground drawn from one texture per tile kind (driving/sim/ground.py)
that stops growing once every look has been seen.

Rendering uses pybullet's EGL plugin in its projective-texture mode by default:
uv = (P V x).xy / w with V = identity and a P that maps world metres onto tiles,
repeated, so the ground is a texture lookup per piece and no shadow map is
drawn. TinyRenderer (CPU) is the named fallback; it samples the pieces' own uv,
laid out to match.
"""

from __future__ import annotations

import logging
import os
import subprocess
import sys
from dataclasses import dataclass, replace
from pathlib import Path

import cv2
import numpy as np
import pybullet as p

from driving.sim.appearance import Appearance, ground_homography, palette_lut, recolour_ground
from driving.sim.camera import CameraParams, projection_matrix, view_matrix
from driving.sim.client import FREE_X, PARK_Z, BodyGroup, BodyPool, SharedClient
from driving.sim.ground import GroundShapes, ground_pieces, piece_look
from driving.sim.lens import Lens
from driving.sim.textures import GROUND_STYLES, check_ground_texture, ground_texture
from driving.world.map import Map, MapObject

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
DISTRACTOR_LOOK = (  # mesh, rgba, height: what stands beside a real Duckietown road
    ("duckie.obj", (1.0, 0.85, 0.0, 1.0), 0.06), ("cone.obj", (1.0, 0.45, 0.05, 1.0), 0.08),
    ("block.obj", (0.6, 0.6, 0.65, 1.0), 0.1), ("tree.obj", (0.15, 0.45, 0.15, 1.0), 0.25),
)
"""Distractor pool body k looks like DISTRACTOR_LOOK[k % 4]."""
BLOCK_COLOURS = {"house": (0.75, 0.35, 0.25, 1.0), "bus": (0.95, 0.75, 0.1, 1.0),
                 "truck": (0.3, 0.4, 0.75, 1.0), "building": (0.6, 0.6, 0.65, 1.0),
                 "wall": (0.8, 0.8, 0.8, 1.0)}


def _object_look(o: MapObject) -> tuple[str, tuple[float, float, float], tuple[float, ...]]:
    """Mesh file, scale and RGBA a map object is drawn with."""
    kind = o.base_kind
    if kind in OBJECT_LOOK:
        mesh, rgba = OBJECT_LOOK[kind]
        return mesh, (o.height,) * 3, rgba
    if kind in ("floor_tag", "tag"):
        return "block.obj", (0.08, 0.08, 0.002), (0.1, 0.1, 0.1, 1.0)
    fl, fw = o.footprint  # blocks, and kinds the map loader let through as generic boxes
    return "block.obj", (fl, fw, o.height), BLOCK_COLOURS.get(kind, (0.6, 0.6, 0.6, 1.0))


@dataclass(frozen=True)
class RenderParams:
    backend: str = "egl"
    """egl (default; GPU EGL where present, Mesa llvmpipe on a CPU) or tiny (TinyRenderer)."""
    fallback: str = "none"
    """What to do when EGL cannot load: none (raise) or tiny (log once and use TinyRenderer)."""
    px_per_tile: int = 160
    """Ground texture resolution."""
    ground: str = "tiles"
    """How the ground is textured: tiles (shared by every map, memory flat) or baked (one texture
    per map, the look recorded before tiles; memory grows per distinct map): see GROUND_STYLES."""
    sky_color: tuple[float, float, float] | None = (0.45, 0.82, 1.0)
    """Background colour (RGB in [0, 1]); None keeps the renderer's own."""
    light_direction: tuple[float, float, float] = (0.3, 0.2, 1.0)
    ambient: float = 0.6
    diffuse: float = 0.5
    specular: float = 0.0
    render_native: bool = False
    """Render at the native 480 x 640 and resize (slow), instead of rendering at the observation size."""


_EGL_STATUS: dict[str, str] = {}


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
    """One map's pybullet world and its camera renderer; `load_map` puts another map in its place."""

    def __init__(self, m: Map, render: RenderParams, camera: CameraParams, width: int,
                 height: int, robot_height: float = 0.12, lens: Lens | None = None,
                 distractors: int = 0):
        """`lens`: a distorting lens (None: pinhole); `distractors`: bodies kept for
        domain randomisation to place off the road (parked when unused)."""
        if isinstance(render.px_per_tile, bool) or not isinstance(render.px_per_tile, int) \
                or render.px_per_tile < 1:
            raise ValueError(f"render.px_per_tile: must be a positive integer, got {render.px_per_tile!r}")
        if render.ground not in GROUND_STYLES:
            raise ValueError(f"render.ground: {render.ground!r} is not one of {GROUND_STYLES}")
        self.params, self.camera = render, camera
        self.width, self.height = width, height
        self.backend = resolve_backend(render.backend, render.fallback)
        check_ground_texture(m, render.px_per_tile)
        self.client = SharedClient.get(self.backend == "egl")
        self._generation = SharedClient.generation
        self._held: list[tuple[tuple, int]] = []  # (look, body) of every body this scene holds
        self._map_bodies: list[tuple[tuple, int]] = []  # the ones that belong to the map
        self._group: BodyGroup = SharedClient.new_group(0.0, 0.0, reach=camera.far)
        self.robot_id = self._mesh("duckiebot.obj", (0.12, 0.12, 0.16, 1.0), robot_height)
        self.distractor_ids = [self._mesh(mesh, rgba, h)
                               for mesh, rgba, h in (DISTRACTOR_LOOK[k % len(DISTRACTOR_LOOK)]
                                                     for k in range(int(distractors)))]
        self.lens = lens
        self.appearance: Appearance | None = None
        self._lut: np.ndarray | None = None
        self._base_camera = camera
        self._set_camera(camera)
        sky = render.sky_color
        self._sky = None if sky is None else np.array([int(255 * c) for c in sky], np.uint8)
        self.load_map(m)

    def load_map(self, m: Map) -> None:
        """Lay this scene out for map `m` in place: the ground's pieces and the objects' bodies
        come from the process's pool and this scene's own, nothing is built that a free body of
        the same look can be; the robot, the distractors and the camera stay. The episode's
        appearance is dropped (the next one is drawn for the new map)."""
        check_ground_texture(m, self.params.px_per_tile)
        self.set_appearance(None)
        ground = ground_texture(m, self.params.px_per_tile, style=self.params.ground)
        group = self._group
        group.grow(ground.x0, ground.x0 + ground.extent)
        spare: dict[tuple, list[int]] = {}
        for look, body in sorted(self._map_bodies, key=lambda held: -held[1]):
            spare.setdefault(look, []).append(body)  # largest id first: pop() gives the smallest
        leaving = set(self._map_bodies)
        self._held = [held for held in self._held if held not in leaving]
        self._map_bodies = []
        px, ts = self.params.px_per_tile, m.tile_size
        ground_ids = []
        egl = SharedClient.egl  # part of every look: the plugin draws only bodies made after it
        for piece in ground_pieces(m, ground):
            shape = piece_look(piece, px, ts)
            body = self._take((egl, *shape), spare,
                              lambda shape=shape: self._body(GroundShapes.shape(shape, ground)))
            group.place(body, (piece.x, piece.y, 0.0))
            ground_ids.append(body)
        object_ids = []
        for o in m.objects:
            mesh, scale, rgba = _object_look(o)
            body = self._take((egl, "mesh", mesh, scale, rgba), spare, lambda mesh=mesh, rgba=rgba, scale=scale:
                              self._body(self._mesh_shape(mesh, rgba, scale)))
            group.place(body, (o.x, o.y, 0.0), self.client.getQuaternionFromEuler([0, 0, o.heading]))
            object_ids.append(body)
        for look, bodies in spare.items():
            for body in bodies:
                group.forget(body)
                BodyPool.give(look, body)
        self._held += self._map_bodies
        self.map, self.ground = m, ground
        self.ground_ids, self.object_ids = ground_ids, object_ids
        self._object_rgba = [_object_look(o)[2] for o in m.objects]
        self._ground_set = np.array(ground_ids, np.int32)
        # In the projective-texture path the ground's uv is the world position over one tile,
        # repeated, so every piece shows its texture once per tile (row 0 north, as in the
        # images); a baked texture spans the whole square [x0, x0 + L] x [y0, y0 + L].
        L, x0, y0 = (ground.extent, ground.x0, ground.y0) if ground.style == "baked" else (ts, 0.0, 0.0)
        self._ptex_view = [1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 1.0]
        self._ptex_proj = [1 / L, 0, 0, 0, 0, -1 / L, 0, 0, 0, 0, 1, 0, -x0 / L, 1 + y0 / L, 0, 1]

    def _take(self, look: tuple, spare: dict[tuple, list[int]], make) -> int:
        """A body of this look for the map: one this scene held for its last map, else the pool's."""
        own = spare.get(look)
        body = own.pop() if own else BodyPool.take(look, make)  # smallest id first, as the pool
        self._map_bodies.append((look, body))
        return body

    def _body(self, shape: int) -> int:
        return self.client.createMultiBody(0, -1, shape, basePosition=[FREE_X, 0, PARK_Z])

    def _mesh_shape(self, mesh: str, rgba, scale) -> int:
        return self.client.createVisualShape(p.GEOM_MESH, fileName=str(MESHES / mesh),
                                             meshScale=list(scale), rgbaColor=list(rgba))

    def _mesh(self, mesh: str, rgba, h: float) -> int:
        """A body of the scene's own (robot, distractor), parked under its ground."""
        scale = (h, h, h)
        look = (SharedClient.egl, "mesh", mesh, scale, tuple(rgba))
        body = BodyPool.take(look, lambda: self._body(self._mesh_shape(mesh, rgba, scale)))
        self._held.append((look, body))
        self._group.place(body, (0.0, 0.0, -10.0))
        return body

    def _set_camera(self, camera: CameraParams) -> None:
        self.camera = camera
        if self.lens is not None:  # the wide pinhole render the lens resamples
            rw, rh = self.lens.render_size
            camera = replace(camera, fov_y_deg=self.lens.fov_y_deg)
        elif self.params.render_native:
            rw, rh = camera.native_width, camera.native_height
        else:
            rw, rh = self.width, self.height
        self._render_size = (rw, rh)
        self._view_camera = camera
        self._proj = projection_matrix(self.client, rw, rh, camera)

    @property
    def offset(self) -> float:
        """Where the scene's x = 0 stands in the shared client now (0 while staged)."""
        return self._group.origin

    def move(self, body: int, x: float, y: float, heading: float, z: float = 0.0) -> None:
        """Put one of this scene's bodies at a pose in the map's frame."""
        q = self.client.getQuaternionFromEuler([0, 0, heading])
        self._group.place(body, (x, y, z), q)

    def set_appearance(self, a: Appearance | None) -> None:
        """Apply one episode's drawn look (None: the scene's own), on the GPU where pybullet can."""
        if a is None and self.appearance is None:
            return  # the default path touches no body
        change = self.client.changeVisualShape
        light = np.array(a.light_rgb if a is not None else (1.0, 1.0, 1.0))
        tint = np.array(a.ground_tint if a is not None else (1.0, 1.0, 1.0))
        ground_rgba = [*(np.clip(light * tint, 0, 1)), 1.0]
        for body in self.ground_ids:
            change(body, -1, rgbaColor=ground_rgba)
        own = self._object_rgba
        gains = a.object_gain if a is not None else ()
        for k, body in enumerate(self.object_ids):
            gain = np.array(gains[k]) if k < len(gains) else 1.0
            rgb = np.clip(np.array(own[k][:3]) * gain * light, 0, 1)
            change(body, -1, rgbaColor=[*rgb, own[k][3]])
        placed = a.distractors if a is not None else ()
        for k, body in enumerate(self.distractor_ids):
            d = placed[k] if k < len(placed) else None
            if d is None:
                self._group.place(body, (0.0, 0.0, -10.0))
                if a is None:  # its own colour again (the pool keeps bodies by look)
                    change(body, -1, rgbaColor=list(DISTRACTOR_LOOK[k % len(DISTRACTOR_LOOK)][1]))
                continue
            self.move(body, d.x, d.y, d.heading)
            change(body, -1, rgbaColor=[*(np.clip(np.array(d.rgba[:3]) * light, 0, 1)), d.rgba[3]])
        self._set_camera(a.camera if a is not None and a.camera is not None else self._base_camera)
        self._lut = palette_lut(a.ground_colours) if a is not None and a.ground_colours else None
        self.appearance = a

    def render_camera(self, x: float, y: float, heading: float) -> np.ndarray:
        """H x W x 3 uint8 RGB image from the robot's camera (through its lens, if any)."""
        c = self.client
        SharedClient.stage(self._group)  # the same pose, the same pixels, in any env
        rw, rh = self._render_size
        view = view_matrix(c, x, y, heading, self.camera)
        a = self.appearance
        light = a.light_direction if a is not None and a.light_direction is not None \
            else self.params.light_direction
        common = dict(shadow=0, lightDirection=list(light), lightDistance=1e5,
                      lightAmbientCoeff=self.params.ambient, lightDiffuseCoeff=self.params.diffuse,
                      lightSpecularCoeff=self.params.specular)
        # The segmentation mask costs about a second render: only when ground pixels change.
        seg_flag = 0 if a is not None and a.changes_ground_pixels else p.ER_NO_SEGMENTATION_MASK
        if self.backend == "egl":
            _, _, rgba, depth, seg = c.getCameraImage(
                rw, rh, view, self._proj, renderer=p.ER_BULLET_HARDWARE_OPENGL,
                flags=p.ER_USE_PROJECTIVE_TEXTURE | seg_flag,
                projectiveTextureView=self._ptex_view, projectiveTextureProj=self._ptex_proj,
                **common)
        else:
            _, _, rgba, depth, seg = c.getCameraImage(
                rw, rh, view, self._proj, renderer=p.ER_TINY_RENDERER, flags=seg_flag, **common)
        rgba = np.asarray(rgba, dtype=np.uint8).reshape(rh, rw, 4)
        img = cv2.cvtColor(rgba, cv2.COLOR_RGBA2RGB)
        if self._sky is not None:
            depth = np.asarray(depth, dtype=np.float32).reshape(rh, rw)
            img[depth >= 0.99999] = self._sky
        if not seg_flag:
            g = self.ground
            hom = None if a.texture_noise is None else ground_homography(
                view, self._proj, rw, rh, g.x0, g.y0, g.extent, a.texture_noise.shape[0])
            mask = np.isin(np.asarray(seg, dtype=np.int32).reshape(rh, rw), self._ground_set)
            recolour_ground(img, mask, self._lut, a.texture_noise, hom)
        if self.lens is not None:
            return self.lens.distort(img)
        if (rw, rh) != (self.width, self.height):
            img = cv2.resize(img, (self.width, self.height), interpolation=cv2.INTER_AREA)
        return img

    def __deepcopy__(self, memo):
        raise TypeError("a Scene holds pybullet bodies and cannot be deep-copied; build a new env")

    def close(self) -> None:
        """Give every body back to the process's pool (out of sight, in its own look) and release
        the group; the shared client (and GL context) stays for the next scene."""
        held = getattr(self, "_held", None)
        if held is None:
            return
        self._held = None
        if self._generation == SharedClient.generation and SharedClient.pid == os.getpid():
            try:
                self.set_appearance(None)
                for look, body in held:
                    self._group.forget(body)
                    BodyPool.give(look, body)
                SharedClient.release(self._group)
            except p.error:
                pass  # the client is gone (the server died, or the interpreter is exiting)
        self.client = None

    def __del__(self):
        self.close()
