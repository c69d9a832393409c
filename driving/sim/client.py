"""The process's one pybullet client, shared by every scene and ray world, and where their bodies stand.

One client per process: pybullet's EGL plugin holds one GL context per process,
and unloading it from any client (which disconnecting a client does) blanks
every other client's camera.

Bodies belong to groups (one map's scene, one ray world). A group's bodies are
placed in the group's own frame and the group stands either at the origin
("staged") or at its parking place far out along -x. A camera renders only a
staged group: the GPU computes in float32, and the same scene drawn 50 m from
the origin rounds vertices and texture coordinates differently from one drawn
at it (measured at 10c6f28: 4-9 % of pixels off by up to 112 levels between
slots). Staging before every render makes a pose give the same pixels in any
env of any process. A group stays staged until another takes the stage, so a
process with one env never moves a body.

Parking places are laid out by extent: each group reserves its own x range,
separated from the stage and from each other by the largest camera far plane
(and ray reach) seen, so nothing parked is within sight or reach of anything.

Bodies are never removed: pybullet reuses body ids after removeBody, while the
EGL plugin keeps the removed body's graphics instance and every texture
(GLInstancingRenderer never deletes one), so removeBody frees little and risks
drawing stale geometry. Dropping the client gives back less than it built (about
6 MB a map measured over 252 make/close cycles: Mesa and the plugin keep the
rest), so the client lives as long as the process and what a closed scene held
waits in `BodyPool` for the next one; with textures shared by tile kind
(driving/sim/textures.py) that is all a process ever builds.
"""

from __future__ import annotations

import heapq
import logging
import os
import pkgutil
import sys
import tempfile
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass, field

import pybullet as p
from pybullet_utils import bullet_client

from driving.files import remove_dead_process_folders

log = logging.getLogger(__name__)
SCENE_FOLDER_PREFIX = "duckdrive_scene_"
"""The temp folder of a process's generated meshes and textures: <prefix><pid>_<random>."""

FREE_X = -1.0e5
"""Where free bodies wait (metres along x): out of every camera's and ray's reach."""
PARK_Z = -20.0
"""Free and parked bodies sit this far below the ground and the ray plane (metres)."""
DEFAULT_REACH = 10.0
"""Metres a parked group must stay clear of others before any camera registers a far plane."""
GAP_MARGIN = 2.0
"""Extra metres between parked groups, beyond the reach."""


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


Pose = tuple[tuple[float, float, float], tuple[float, float, float, float]]


@dataclass(eq=False)
class BodyGroup:
    """Bodies placed in one frame, staged at the origin or parked at `parking` (x, metres)."""

    lo: float
    """Smallest local x any body of the group may reach (metres)."""
    hi: float
    """Largest local x."""
    parking: float = 0.0
    origin: float = 0.0
    """Where local x = 0 stands in the client now: 0 when staged, `parking` otherwise."""
    in_use: bool = True
    poses: dict[int, Pose] = field(default_factory=dict)
    companions: list[BodyGroup] = field(default_factory=list)
    """Groups staged together with this one (a camera scene's ray world)."""
    host: BodyGroup | None = None

    @property
    def staged(self) -> bool:
        return self.origin == 0.0 and SharedClient.staged is self.view_root

    @property
    def view_root(self) -> BodyGroup:
        return self.host if self.host is not None else self

    def place(self, body: int, pos: tuple[float, float, float],
              quat: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)) -> None:
        """Put a body at `pos` in the group's frame (and remember it for the group's moves)."""
        pose = ((float(pos[0]), float(pos[1]), float(pos[2])), tuple(float(q) for q in quat))
        self.poses[body] = pose
        SharedClient.client.resetBasePositionAndOrientation(
            body, [pose[0][0] + self.origin, pose[0][1], pose[0][2]], list(pose[1]))

    def forget(self, body: int) -> None:
        """The body leaves the group (it was handed to another owner)."""
        self.poses.pop(body, None)

    def grow(self, lo: float, hi: float) -> None:
        """Make room for bodies out to [lo, hi] (parking places move if needed)."""
        if lo < self.lo or hi > self.hi:
            self.lo, self.hi = min(self.lo, lo), max(self.hi, hi)
            SharedClient.relayout()

    def _move_to(self, origin: float) -> None:
        if origin == self.origin:
            return
        self.origin = origin
        reset = SharedClient.client.resetBasePositionAndOrientation
        for body, (pos, quat) in self.poses.items():
            reset(body, [pos[0] + origin, pos[1], pos[2]], list(quat))


class SharedClient:
    """The process's client, its groups of bodies and the stage (class-level: one per process)."""

    client: bullet_client.BulletClient | None = None
    egl = False
    pid: int | None = None
    groups: list[BodyGroup] = []
    staged: BodyGroup | None = None
    reach = DEFAULT_REACH
    generation = 0
    """Counts clients made in this process; a holder of an older client's bodies must not touch them."""
    _files: tempfile.TemporaryDirectory | None = None

    @classmethod
    def get(cls, want_egl: bool = False) -> bullet_client.BulletClient:
        """The client (a fresh one after a fork), with the EGL plugin loaded when asked."""
        if cls.client is None or cls.pid != os.getpid():
            cls.client = bullet_client.BulletClient(connection_mode=p.DIRECT)
            # pybullet's texture cache is keyed by file name and outlives clients: stale pixels
            # for a reused name, and memory that nothing gives back.
            cls.client.setPhysicsEngineParameter(enableFileCaching=0)
            cls.pid, cls.egl, cls.groups, cls.staged = os.getpid(), False, [], None
            cls.generation += 1
        if want_egl and not cls.egl:
            with _quiet_stdout():
                plugin = cls.client.loadPlugin(
                    pkgutil.get_loader("eglRenderer").get_filename(), "_eglRendererPlugin")
            if plugin < 0:
                raise RuntimeError("pybullet EGL plugin failed to load in this process")
            cls.egl = True
        return cls.client

    @classmethod
    def files_dir(cls) -> str:
        """A folder for generated meshes and textures, removed when the process exits."""
        if cls._files is None:
            # the PID in the name lets a later process remove what a killed one left
            # (driving.files.remove_dead_process_folders)
            remove_dead_process_folders(SCENE_FOLDER_PREFIX)
            cls._files = tempfile.TemporaryDirectory(prefix=f"{SCENE_FOLDER_PREFIX}{os.getpid()}_")
        return cls._files.name

    @classmethod
    def new_group(cls, lo: float, hi: float, reach: float = 0.0) -> BodyGroup:
        """A group in use for bodies spanning local x in [lo, hi]; it takes the stage if free.

        `reach` is how far its camera sees (the far plane) or its rays reach:
        parked groups keep at least that far from each other and the stage.
        """
        cls.get()
        group = BodyGroup(float(lo), float(hi))
        cls.groups.append(group)
        cls.reach = max(cls.reach, float(reach))
        cls.relayout()
        if cls.staged is None:
            cls.staged = group
            group.origin = 0.0
        else:
            group.origin = group.parking
        return group

    @classmethod
    def attach(cls, companion: BodyGroup, host: BodyGroup) -> None:
        """Stage `companion` whenever `host` is staged (and the reverse)."""
        companion.host = host
        host.companions.append(companion)
        companion._move_to(host.origin)

    @classmethod
    def group_at(cls, origin: float) -> BodyGroup | None:
        """The group in use whose local x = 0 stands at `origin` now (at most one does)."""
        for g in cls.groups:
            if g.in_use and g.host is None and g.origin == origin:
                return g
        return None

    @classmethod
    def relayout(cls) -> None:
        """Give every group a parking place clear of the stage and of each other; move parked ones."""
        if not cls.groups:
            return
        gap = cls.reach + GAP_MARGIN
        cursor = min(g.lo for g in cls.groups) - gap  # the stage's far edge, whatever is staged
        for g in cls.groups:
            if g.host is not None:
                continue  # a companion parks with its host
            span = [g] + g.companions
            hi = max(c.hi for c in span)
            lo = min(c.lo for c in span)
            g.parking = cursor - hi
            cursor = g.parking + lo - gap
            for c in span:
                c.parking = g.parking
                if not c.staged:
                    c._move_to(c.parking)

    @classmethod
    def stage(cls, group: BodyGroup) -> None:
        """Bring `group` (with its host and companions) to the origin; park what stood there."""
        root = group.view_root
        if cls.staged is root and root.origin == 0.0:
            return
        if cls.staged is not None and cls.staged is not root:
            old = cls.staged
            for g in [old] + old.companions:
                g._move_to(g.parking)
        cls.staged = root
        for g in [root] + root.companions:
            g._move_to(0.0)

    @classmethod
    def release(cls, group: BodyGroup) -> None:
        """The group is no longer in use: park what it still holds; a group that holds nothing goes."""
        group.in_use = False
        if group.host is not None:
            group.host.companions.remove(group)
            group.host = None
            group._move_to(group.parking)
        elif cls.staged is group:
            for g in [group] + group.companions:
                g._move_to(g.parking)
            cls.staged = None
        if not group.poses and not group.companions:
            cls.groups.remove(group)  # nothing left to park (a ray world hands its bodies on)


class BodyPool:
    """Free bodies of the process's client by look, out of sight, for the next scene that needs one.

    A look is whatever fixes a body's geometry and texture (mesh file, scale, colour): a body
    taken from the pool is placed, never rebuilt. The EGL plugin draws only bodies made after it
    was loaded, so a look says whether it was (`SharedClient.egl` when the body was made).
    """

    generation: int | None = None
    pid: int | None = None
    free: dict[tuple, list[int]] = {}

    @classmethod
    def _current(cls) -> None:
        if cls.generation != SharedClient.generation or cls.pid != os.getpid():
            cls.generation, cls.pid, cls.free = SharedClient.generation, os.getpid(), {}

    @classmethod
    def take(cls, look: tuple, make: Callable[[], int]) -> int:
        """The free body of this look with the smallest id, or a new one from `make()`.

        Smallest first, so that the same scene after the same closes gets the same bodies in
        the same roles: which body plays a role can change a pixel (measured: one pixel at a
        duckiebot's edge changed when the robot and a map's duckiebot swapped bodies).
        """
        cls._current()
        free = cls.free.get(look)
        return heapq.heappop(free) if free else make()

    @classmethod
    def give(cls, look: tuple, body: int) -> None:
        """The body is free again: out of sight until taken."""
        cls._current()
        SharedClient.client.resetBasePositionAndOrientation(body, [FREE_X, 0, PARK_Z], [0, 0, 0, 1])
        heapq.heappush(cls.free.setdefault(look, []), body)

    @classmethod
    def count(cls) -> int:
        """Free bodies waiting (all looks)."""
        cls._current()
        return sum(len(b) for b in cls.free.values())
