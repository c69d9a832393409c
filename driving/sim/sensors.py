"""Range sensors by pybullet ray casts, and the collision bodies they see.

Two presets, after the two navigation seeds:

- `laser20` (seed 000): the front 180 degrees cut into 20 sectors of 9 degrees,
  each reading the minimum over `rays_per_sector` rays spread across it. Sector 0
  is the rightmost (-90 .. -81 degrees), sector 19 the leftmost (+81 .. +90),
  as the seed's `gaps` run from -pi/2 to +pi/2.
- `epuck8` (seed 001): the e-puck's 8 infra-red proximity sensors, one ray each
  (a cone with `sector_width_deg` > 0), at the orientations of the Webots e-puck
  (ps0 .. ps7, radians 1.27, 0.77, 0, 5.21, 4.21, pi, 2.37, 1.87 about the
  robot's z with forward at pi/2): -17.2, -45.9, -90, -151.5, +151.2, +90,
  +45.8, +17.1 degrees from the heading, counter-clockwise positive.

A reading is the distance in metres from the sensor's mount point (on a circle
of `mount_radius` around the robot's axle centre) to the first hit, or
`max_range` when nothing is hit; Gaussian noise of `noise_std` metres is added
and the result clipped to [0, max_range].

`RayWorld` holds the bodies the rays hit: boxes and cylinders with collision
and visual shapes, in the process's one shared pybullet client (see
driving/sim/client.py) as one group of bodies, or as the companion of a camera
scene's group (then they are staged with it and show in its camera). Bodies are
never removed (the shared client's rule): a world re-places a fixed pool of
bodies, parks unused ones below the floor, and on close gives its bodies back
to a process-wide pool for the next world.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace

import numpy as np
import pybullet as p

from driving.sim.client import DEFAULT_REACH, BodyGroup, SharedClient

PARK_Z = -20.0  # parked bodies sit far below the ray plane
FREE_X = -1.0e5  # free bodies wait here, out of every camera's and ray's reach
RESERVE = (-10.0, 50.0)  # local x a ray world reserves before its solids say more
EPUCK_WEBOTS_RAD = (1.27, 0.77, 0.0, 5.21, 4.21, math.pi, 2.37, 1.87)


def _wrap(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


@dataclass(frozen=True)
class RangeSensorSpec:
    """Geometry and noise of a ring of range sensors."""

    name: str
    """Preset name (laser20, epuck8) or a free label."""
    angles_deg: tuple[float, ...]
    """Sector centres, degrees from the heading, counter-clockwise positive."""
    sector_width_deg: float
    """Angular width of each sector; 0 casts one ray per sector."""
    rays_per_sector: int
    """Rays spread evenly across a sector; the reading is their minimum."""
    max_range: float
    """Reading when nothing is hit, metres."""
    mount_radius: float = 0.0
    """Rays start this far from the axle centre along their direction, metres."""
    height: float = 0.05
    """Height of the ray plane above the floor, metres."""
    noise_std: float = 0.0
    """Std of the Gaussian noise added to each reading, metres."""

    @property
    def num_sectors(self) -> int:
        return len(self.angles_deg)


PRESETS: dict[str, RangeSensorSpec] = {
    "laser20": RangeSensorSpec(
        name="laser20", angles_deg=tuple(-90.0 + 9.0 * (i + 0.5) for i in range(20)),
        sector_width_deg=9.0, rays_per_sector=5, max_range=3.0),
    "epuck8": RangeSensorSpec(
        name="epuck8",
        angles_deg=tuple(round(math.degrees(_wrap(a - math.pi / 2)), 1) for a in EPUCK_WEBOTS_RAD),
        sector_width_deg=0.0, rays_per_sector=1, max_range=0.5, mount_radius=0.08),
}


def make_sensor_spec(preset: str = "laser20", **overrides) -> RangeSensorSpec:
    """A preset with some fields replaced (None values keep the preset's)."""
    if preset not in PRESETS:
        raise ValueError(f"sensor.preset: unknown preset {preset!r} (one of {sorted(PRESETS)})")
    spec = PRESETS[preset]
    known = {f for f in RangeSensorSpec.__dataclass_fields__} - {"name"}
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise ValueError(f"sensor: unknown field(s) {unknown}; known: {sorted(known)}")
    changes = {k: (tuple(v) if isinstance(v, list) else v) for k, v in overrides.items()
               if v is not None}
    spec = replace(spec, **changes)
    if spec.max_range <= 0 or spec.rays_per_sector < 1 or spec.noise_std < 0:
        raise ValueError(f"sensor: need max_range > 0, rays_per_sector >= 1, noise_std >= 0; "
                         f"got {spec.max_range}, {spec.rays_per_sector}, {spec.noise_std}")
    return spec


class RangeSensor:
    """Casts a spec's rays into a pybullet client and reduces them to one reading per sector."""

    def __init__(self, spec: RangeSensorSpec):
        self.spec = spec
        n = spec.rays_per_sector
        width = math.radians(spec.sector_width_deg)
        spread = (np.arange(n) + 0.5) / n * width - width / 2 if n > 1 else np.zeros(1)
        centres = np.radians(np.asarray(spec.angles_deg, dtype=np.float64))
        # (sectors, rays) ray angles relative to the heading.
        self.ray_angles = centres[:, None] + spread[None, :]
        self.sector_angles = centres

    @property
    def num_sectors(self) -> int:
        return self.spec.num_sectors

    @property
    def max_range(self) -> float:
        return self.spec.max_range

    def rays(self, x: float, y: float, heading: float, offset: float = 0.0
             ) -> tuple[np.ndarray, np.ndarray]:
        """(from, to) points, each (sectors * rays, 3), in the client's frame."""
        s = self.spec
        a = (heading + self.ray_angles).reshape(-1)
        c, sn = np.cos(a), np.sin(a)
        start = np.stack([x + offset + s.mount_radius * c, y + s.mount_radius * sn,
                          np.full_like(a, s.height)], axis=1)
        end = start.copy()
        end[:, 0] += s.max_range * c
        end[:, 1] += s.max_range * sn
        return start, end

    def cast(self, client, x: float, y: float, heading: float, offset: float = 0.0
             ) -> np.ndarray:
        """Noise-free readings, float64 (sectors,), metres from each mount point."""
        start, end = self.rays(x, y, heading, offset)
        hits = client.rayTestBatch(start.tolist(), end.tolist(), numThreads=1)
        frac = np.array([h[2] if h[0] >= 0 else 1.0 for h in hits], dtype=np.float64)
        ranges = frac.reshape(self.ray_angles.shape).min(axis=1) * self.spec.max_range
        # Bullet works in float32: a world cast while parked (tens of metres out) moves hits
        # by ~1e-5 m. Rounding to 0.1 mm makes such readings (nearly always) match a staged
        # world's; RayWorld.cast stages first and matches exactly.
        return np.round(ranges, 4)

    def add_noise(self, ranges: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Readings as the robot sees them: with Gaussian noise, clipped to [0, max_range]."""
        if self.spec.noise_std > 0:
            ranges = ranges + rng.normal(0.0, self.spec.noise_std, ranges.shape)
        return np.clip(ranges, 0.0, self.spec.max_range)

    def hit_points(self, x: float, y: float, heading: float, ranges: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
        """(mount points, end points), each (sectors, 2), along each sector's centre (drawing)."""
        a = heading + self.sector_angles
        c, s = np.cos(a), np.sin(a)
        r0 = self.spec.mount_radius
        start = np.stack([x + r0 * c, y + r0 * s], axis=1)
        return start, start + np.stack([c, s], axis=1) * np.asarray(ranges)[:, None]


# -- the bodies rays hit ------------------------------------------------------------------------

@dataclass(frozen=True)
class Solid:
    """A box or an upright cylinder standing on the floor (world frame, no scene offset)."""

    kind: str
    """box or cylinder."""
    x: float
    y: float
    heading: float
    length: float
    """Box: size along the heading; cylinder: diameter, metres."""
    width: float
    """Box: size across the heading; cylinder: diameter, metres."""
    height: float
    """Metres."""

    @property
    def radius(self) -> float:
        """Bounding circle (the cylinder's own radius)."""
        return 0.5 * (self.length if self.kind == "cylinder" else math.hypot(self.length, self.width))

    @property
    def shape_key(self) -> tuple:
        return (self.kind, round(self.length, 4), round(self.width, 4), round(self.height, 4))


COLOURS = {"wall": (0.75, 0.75, 0.78, 1.0), "box": (0.65, 0.42, 0.22, 1.0),
           "cylinder": (0.2, 0.45, 0.8, 1.0), "marker": (0.1, 0.85, 0.2, 1.0)}


class _Pool:
    """Process-wide free bodies (by shape), for reuse by the next RayWorld of the same client."""

    generation: int | None = None
    bodies: dict[tuple, list[int]] = {}

    @classmethod
    def check(cls) -> None:
        if cls.generation != SharedClient.generation or SharedClient.pid != os.getpid():
            cls.generation, cls.bodies = SharedClient.generation, {}


class RayWorld:
    """Solids in the shared pybullet client, placed and re-placed by pose in the world's own frame.

    `client`/`offset`: a camera scene's client and its `offset`; the world then
    joins that scene's group (its solids show in the camera). Without them the
    world is a group of its own.
    """

    def __init__(self, client=None, offset: float | None = None, colour_by: str = "kind"):
        self.client = SharedClient.get()
        if client is not None and client is not self.client:
            raise ValueError("RayWorld: bodies live in the process's shared client (driving.sim.client)")
        _Pool.check()
        host = None if offset is None else SharedClient.group_at(float(offset))
        if offset is not None and host is None:
            raise ValueError(f"RayWorld: no scene stands at offset {offset}; pass a live scene's offset")
        self.group: BodyGroup = SharedClient.new_group(*RESERVE, reach=DEFAULT_REACH)
        if host is not None:
            SharedClient.attach(self.group, host)
        self._generation = SharedClient.generation
        self._bodies: dict[tuple, list[int]] = {}  # shape key -> bodies this world holds
        self._marker: int | None = None
        self.solids: tuple[Solid, ...] = ()

    @property
    def offset(self) -> float:
        """Where the world's x = 0 stands in the client now (0 while staged): cast rays from there."""
        return self.group.origin

    def stage(self) -> None:
        """Bring this world (and its scene) to the origin, so rays read the same in any env."""
        SharedClient.stage(self.group)

    def cast(self, sensor: RangeSensor, x: float, y: float, heading: float) -> np.ndarray:
        """Noise-free readings of `sensor` at a pose, cast with the world staged."""
        self.stage()
        return sensor.cast(self.client, x, y, heading, self.offset)

    def _new_body(self, key: tuple, colour: tuple) -> int:
        c = self.client
        kind, length, width, height = key
        if kind == "cylinder":
            cs = c.createCollisionShape(p.GEOM_CYLINDER, radius=length / 2, height=height)
            vs = c.createVisualShape(p.GEOM_CYLINDER, radius=length / 2, length=height,
                                     rgbaColor=list(colour))
        else:
            half = [length / 2, width / 2, height / 2]
            cs = c.createCollisionShape(p.GEOM_BOX, halfExtents=half)
            vs = c.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=list(colour))
        return c.createMultiBody(0, cs, vs, basePosition=[FREE_X, 0, PARK_Z])

    def _body(self, key: tuple, index: int, colour: tuple) -> int:
        held = self._bodies.setdefault(key, [])
        while len(held) <= index:
            free = _Pool.bodies.get(key)
            held.append(free.pop() if free else self._new_body(key, colour))
        return held[index]

    def set_solids(self, solids: list[Solid] | tuple[Solid, ...],
                   colours: list[str] | None = None) -> None:
        """Place exactly these solids; bodies held beyond them are parked."""
        c = self.client
        if solids:
            reach = max(s.radius for s in solids)
            self.group.grow(min(s.x for s in solids) - reach, max(s.x for s in solids) + reach)
        used: dict[tuple, int] = {}
        for k, s in enumerate(solids):
            key = s.shape_key
            index = used.get(key, 0)
            used[key] = index + 1
            colour = COLOURS.get(colours[k] if colours else s.kind, COLOURS["box"])
            body = self._body(key, index, colour)
            self.group.place(body, (s.x, s.y, s.height / 2), c.getQuaternionFromEuler([0, 0, s.heading]))
        for key, held in self._bodies.items():
            for body in held[used.get(key, 0):]:
                self.group.place(body, (0.0, 0.0, PARK_Z))
        self.solids = tuple(solids)

    def move_marker(self, x: float, y: float, radius: float = 0.1) -> None:
        """A visual-only goal marker (no collision shape, so rays pass through it), for cameras."""
        c = self.client
        if self._marker is None:
            key = ("marker", round(radius, 4))
            free = _Pool.bodies.get(key)
            if free:
                self._marker = free.pop()
            else:
                vs = c.createVisualShape(p.GEOM_CYLINDER, radius=radius, length=0.01,
                                         rgbaColor=list(COLOURS["marker"]))
                self._marker = c.createMultiBody(0, -1, vs, basePosition=[FREE_X, 0, PARK_Z])
            self._marker_key = key
        self.group.place(self._marker, (x, y, 0.006))

    def close(self) -> None:
        """Give every body back to the process pool (out of sight and reach) and release the group."""
        if self.client is None:
            return
        if self.client is SharedClient.client and self._generation == SharedClient.generation:
            held = [(key, b) for key, bodies in self._bodies.items() for b in bodies]
            if self._marker is not None:
                held.append((self._marker_key, self._marker))
            for key, body in held:
                self.group.forget(body)
                self.client.resetBasePositionAndOrientation(body, [FREE_X, 0, PARK_Z], [0, 0, 0, 1])
                _Pool.bodies.setdefault(key, []).append(body)
            SharedClient.release(self.group)
        self._bodies, self._marker = {}, None
        self.client = None

    def __del__(self):
        try:
            self.close()
        except p.error:
            pass
