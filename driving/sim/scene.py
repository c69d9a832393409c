"""The pybullet world of one map: one textured ground quad, object meshes, the robot.

Built once per env; reset moves bodies and never rebuilds (rebuilding leaks
memory in the EGL plugin). All scenes of a process live in the one shared
pybullet client of driving/sim/client.py, each as a group of bodies that is
staged at the origin before its camera renders (so a pose gives the same pixels
in any env) and parked out of sight otherwise. A closed scene's bodies wait in
a small pool for the next scene of the same map; when the pool overflows and no
scene is open, the client is dropped, which is the only way pybullet gives back
an EGL texture's memory.

Rendering uses pybullet's EGL plugin in its projective-texture mode by default:
uv = (P V x).xy / w with V = identity and a P that maps the texture's world
square onto [0, 1]^2, so the whole baked map is one texture lookup and no
shadow map is drawn. TinyRenderer (CPU) is the named fallback; it samples the
quad's own uv, laid out to match.
"""

from __future__ import annotations

import itertools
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
from driving.sim.client import BodyGroup, SharedClient
from driving.sim.lens import Lens
from driving.sim.textures import GroundTexture, bake_ground_texture, check_ground_texture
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
DISTRACTOR_LOOK = (  # mesh, rgba, height: what stands beside a real Duckietown road
    ("duckie.obj", (1.0, 0.85, 0.0, 1.0), 0.06), ("cone.obj", (1.0, 0.45, 0.05, 1.0), 0.08),
    ("block.obj", (0.6, 0.6, 0.65, 1.0), 0.1), ("tree.obj", (0.15, 0.45, 0.15, 1.0), 0.25),
)
"""Distractor pool body k looks like DISTRACTOR_LOOK[k % 4]."""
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


POOL_SCENES = 8
"""Closed scenes kept for reuse by the next scene of the same map."""
POOL_BYTES = 1 << 30
"""Estimated bytes of closed scenes kept (their textures dominate)."""
KEPT_BYTES_PER_TEXEL = 16
"""What a built ground keeps per texel (measured ~15 with EGL, ~11 with TinyRenderer, 2.2 M texels)."""
_ground_names = itertools.count()


@dataclass
class _Built:
    """Bodies of one built map in the shared client, reusable by a later Scene of the same map."""

    group: BodyGroup
    ground: GroundTexture
    ground_id: int
    object_ids: list[int]
    robot_id: int
    distractor_ids: list[int]
    object_rgba: list[tuple[float, float, float, float]]
    """Each object's own colour (what a scene restores when an episode's appearance is dropped)."""
    generation: int
    """The SharedClient generation the bodies live in."""

    @property
    def nbytes(self) -> int:
        return self.ground.image.shape[0] * self.ground.image.shape[1] * KEPT_BYTES_PER_TEXEL


class _Parked:
    """Closed scenes by map key, oldest first, bounded by POOL_SCENES and POOL_BYTES.

    When the bound is passed and no scene or ray world is open, the whole client
    is recycled: pybullet frees EGL textures no other way (removeBody keeps them).
    While something is open the scenes stay parked (freeing is impossible), and a
    warning says so once if they pass POOL_BYTES.
    """

    scenes: list[tuple[tuple, _Built]] = []
    warned = False

    @classmethod
    def _current(cls) -> None:
        cls.scenes = [(k, b) for k, b in cls.scenes
                      if b.generation == SharedClient.generation and SharedClient.pid == os.getpid()]

    @classmethod
    def take(cls, key: tuple) -> _Built | None:
        cls._current()
        for n, (k, built) in enumerate(cls.scenes):
            if k == key:
                del cls.scenes[n]
                return built
        return None

    @classmethod
    def give_back(cls, key: tuple, built: _Built) -> None:
        cls._current()
        cls.scenes.append((key, built))
        held = sum(b.nbytes for _, b in cls.scenes)
        if len(cls.scenes) <= POOL_SCENES and held <= POOL_BYTES:
            return
        if SharedClient.recycle_if_idle():
            cls.scenes = []
        elif held > POOL_BYTES and not cls.warned:
            cls.warned = True
            log.warning("%d closed scenes (about %d MB) stay parked: pybullet cannot free an EGL "
                        "texture while any scene of the process is open; they are freed when all "
                        "envs of the process are closed.", len(cls.scenes), held >> 20)


def _scene_key(m: Map, render: RenderParams, robot_height: float, distractors: int) -> tuple:
    tiles = tuple(tuple(row) for row in m.tiles)
    return (m.tile_size, tiles, tuple(m.objects), render.px_per_tile, robot_height, distractors)


class Scene:
    """One map's pybullet world and its camera renderer."""

    def __init__(self, m: Map, render: RenderParams, camera: CameraParams, width: int,
                 height: int, robot_height: float = 0.12, lens: Lens | None = None,
                 distractors: int = 0):
        """`lens`: a distorting lens (None: pinhole); `distractors`: bodies kept for
        domain randomisation to place off the road (built once, parked when unused)."""
        if isinstance(render.px_per_tile, bool) or not isinstance(render.px_per_tile, int) \
                or render.px_per_tile < 1:
            raise ValueError(f"render.px_per_tile: must be a positive integer, got {render.px_per_tile!r}")
        self.map, self.params, self.camera = m, render, camera
        self.width, self.height = width, height
        self.backend = resolve_backend(render.backend, render.fallback)
        self.client = SharedClient.get(self.backend == "egl")
        self._key = _scene_key(m, render, robot_height, int(distractors))
        built = _Parked.take(self._key)
        if built is None:
            built = self._build(robot_height, int(distractors))
        else:
            SharedClient.reuse(built.group, reach=camera.far)
        self._built = built
        self.ground, self.ground_id = built.ground, built.ground_id
        self.object_ids, self.robot_id = built.object_ids, built.robot_id
        self.distractor_ids = built.distractor_ids
        self.lens = lens
        self.appearance: Appearance | None = None
        self._lut: np.ndarray | None = None
        self._base_camera = camera
        self._set_camera(camera)
        # In the group's own frame: the texture square starts at (x0, y0) whatever the parking place.
        L, x0, y0 = self.ground.extent, self.ground.x0, self.ground.y0
        self._ptex_view = [1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 1.0]
        self._ptex_proj = [1 / L, 0, 0, 0, 0, -1 / L, 0, 0, 0, 0, 1, 0, -x0 / L, 1 + y0 / L, 0, 1]
        sky = render.sky_color
        self._sky = None if sky is None else np.array([int(255 * c) for c in sky], np.uint8)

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
        return self._built.group.origin

    def _build(self, robot_height: float, distractors: int) -> _Built:
        m = self.map
        check_ground_texture(m, self.params.px_per_tile)
        ground = bake_ground_texture(m, self.params.px_per_tile)
        group = SharedClient.new_group(ground.x0, ground.x0 + ground.extent, reach=self.camera.far)
        ground_id = self._build_ground(group, ground)
        object_ids = [self._add_object(group, o) for o in m.objects]
        robot_id = self._add_mesh(group, "duckiebot.obj", (0.12, 0.12, 0.16, 1.0), robot_height)
        distractor_ids = [self._add_mesh(group, mesh, rgba, h)
                          for mesh, rgba, h in (DISTRACTOR_LOOK[k % len(DISTRACTOR_LOOK)]
                                                for k in range(distractors))]
        rgba = [tuple(self.client.getVisualShapeData(b)[0][7]) for b in object_ids]
        return _Built(group, ground, ground_id, object_ids, robot_id, distractor_ids, rgba,
                      SharedClient.generation)

    def _build_ground(self, group: BodyGroup, ground: GroundTexture) -> int:
        """One quad whose OBJ names its own texture (an MTL with map_Kd).

        Texturing through changeVisualShape(textureUniqueId=...) textured another
        scene's quad here once several scenes shared the client; a mesh that
        carries its texture cannot be mixed up. Every ground gets files of its
        own name (pybullet may cache a texture by file name), deleted once loaded.
        """
        c = self.client
        L = ground.extent
        folder = Path(SharedClient.files_dir())
        stem = f"ground_{os.getpid()}_{next(_ground_names)}"
        # pybullet samples texture row 0 at v = 0 (the quad's south edge) in
        # both backends, while GroundTexture keeps row 0 north: flip once here.
        cv2.imwrite(str(folder / f"{stem}.png"),
                    cv2.cvtColor(np.ascontiguousarray(ground.image[::-1]), cv2.COLOR_RGB2BGR))
        (folder / f"{stem}.mtl").write_text(
            f"newmtl ground\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\nmap_Kd {stem}.png\n")
        quad = (MESHES / "quad.obj").read_text()
        (folder / f"{stem}.obj").write_text(f"mtllib {stem}.mtl\nusemtl ground\n" + quad)
        vs = c.createVisualShape(p.GEOM_MESH, fileName=str(folder / f"{stem}.obj"), meshScale=[L, L, 1])
        body = c.createMultiBody(0, -1, vs, basePosition=[0, 0, -10])
        for suffix in (".png", ".mtl", ".obj"):
            (folder / f"{stem}{suffix}").unlink(missing_ok=True)
        group.place(body, (ground.x0, ground.y0, 0.0))
        return body

    def _add_mesh(self, group: BodyGroup, mesh: str, rgba, h: float, scale=None) -> int:
        scale = scale or [h, h, h]
        vs = self.client.createVisualShape(p.GEOM_MESH, fileName=str(MESHES / mesh),
                                           meshScale=scale, rgbaColor=list(rgba))
        body = self.client.createMultiBody(0, -1, vs, basePosition=[0, 0, -10])
        group.place(body, (0.0, 0.0, -10.0))
        return body

    def _add_object(self, group: BodyGroup, o) -> int:
        kind = o.base_kind
        if kind in OBJECT_LOOK:
            mesh, rgba = OBJECT_LOOK[kind]
            body = self._add_mesh(group, mesh, rgba, o.height)
        elif kind in ("floor_tag", "tag"):
            body = self._add_mesh(group, "block.obj", (0.1, 0.1, 0.1, 1.0), 0.002, [0.08, 0.08, 0.002])
        else:  # blocks, and kinds the map loader let through as generic boxes
            fl, fw = o.footprint
            body = self._add_mesh(group, "block.obj", BLOCK_COLOURS.get(kind, (0.6, 0.6, 0.6, 1.0)),
                                  o.height, [fl, fw, o.height])
        q = self.client.getQuaternionFromEuler([0, 0, o.heading])
        group.place(body, (o.x, o.y, 0.0), q)
        return body

    def move(self, body: int, x: float, y: float, heading: float, z: float = 0.0) -> None:
        """Put one of this scene's bodies at a pose in the map's frame."""
        q = self.client.getQuaternionFromEuler([0, 0, heading])
        self._built.group.place(body, (x, y, z), q)

    def set_appearance(self, a: Appearance | None) -> None:
        """Apply one episode's drawn look (None: the scene's own), on the GPU where pybullet can."""
        if a is None and self.appearance is None:
            return  # the default path touches no body
        change = self.client.changeVisualShape
        light = np.array(a.light_rgb if a is not None else (1.0, 1.0, 1.0))
        tint = np.array(a.ground_tint if a is not None else (1.0, 1.0, 1.0))
        change(self.ground_id, -1, rgbaColor=[*(np.clip(light * tint, 0, 1)), 1.0])
        own = self._built.object_rgba
        gains = a.object_gain if a is not None else ()
        for k, body in enumerate(self.object_ids):
            gain = np.array(gains[k]) if k < len(gains) else 1.0
            rgb = np.clip(np.array(own[k][:3]) * gain * light, 0, 1)
            change(body, -1, rgbaColor=[*rgb, own[k][3]])
        placed = a.distractors if a is not None else ()
        for k, body in enumerate(self.distractor_ids):
            d = placed[k] if k < len(placed) else None
            if d is None:
                self._built.group.place(body, (0.0, 0.0, -10.0))
                continue
            self.move(body, d.x, d.y, d.heading)
            change(body, -1, rgbaColor=[*(np.clip(np.array(d.rgba[:3]) * light, 0, 1)), d.rgba[3]])
        self._set_camera(a.camera if a is not None and a.camera is not None else self._base_camera)
        self._lut = palette_lut(a.ground_colours) if a is not None and a.ground_colours else None
        self.appearance = a

    def render_camera(self, x: float, y: float, heading: float) -> np.ndarray:
        """H x W x 3 uint8 RGB image from the robot's camera (through its lens, if any)."""
        c = self.client
        SharedClient.stage(self._built.group)  # the same pose, the same pixels, in any env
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
            mask = np.asarray(seg, dtype=np.int32).reshape(rh, rw) == self.ground_id
            recolour_ground(img, mask, self._lut, a.texture_noise, hom)
        if self.lens is not None:
            return self.lens.distort(img)
        if (rw, rh) != (self.width, self.height):
            img = cv2.resize(img, (self.width, self.height), interpolation=cv2.INTER_AREA)
        return img

    def __deepcopy__(self, memo):
        raise TypeError("a Scene holds pybullet bodies and cannot be deep-copied; build a new env")

    def close(self) -> None:
        """Park this scene's bodies for reuse; the shared client (and GL context) stays while in use."""
        built = getattr(self, "_built", None)
        if built is not None:
            self._built = None
            if built.generation == SharedClient.generation and SharedClient.pid == os.getpid():
                try:
                    self._built = built  # a pooled scene must come back with its own look
                    self.set_appearance(None)
                    self._built = None
                    built.group.place(built.robot_id, (0.0, 0.0, -10.0))
                except p.error:
                    pass  # the client died under us: nothing to park
                SharedClient.release(built.group)
                _Parked.give_back(self._key, built)
        self.client = None

    def __del__(self):
        self.close()
