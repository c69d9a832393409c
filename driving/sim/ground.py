"""A map's ground as pieces: one quad per road tile, square blocks of every other kind.

Every piece is drawn with one of a fixed set of textures (a tile kind and
orientation, driving/sim/textures.py), loaded once per client, so a new map adds
no texture and its pieces come from the pool of free bodies. In the EGL
projective-texture path the shader's texture coordinate is the world position
over one tile, repeated, so each piece shows its texture once per tile whatever
its size; TinyRenderer reads the quads' own uv, which count tiles the same way.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import pybullet as p

from driving.sim.client import SharedClient
from driving.sim.textures import GroundTexture, tile_look, tile_texture
from driving.world.map import Map


@dataclass(frozen=True)
class GroundPiece:
    kind: str
    orientation: str
    """The tile texture ("-" for kinds without markings)."""
    span: int
    """Tiles per side (1 for a map tile, more for floor blocks)."""
    x: float
    y: float
    """South-west corner, metres, the map's frame."""


def ground_pieces(m: Map, ground: GroundTexture) -> list[GroundPiece]:
    """The map's road tiles one piece each; every other kind (the floor around the map included)
    in aligned square blocks whose sides are powers of two tiles, largest first, so a map of n
    tiles a side needs O(n) blocks of each kind (a block of a kind without markings draws what
    its tiles would). A baked ground is one piece, the whole square, named by the map's tiles."""
    ts, margin = m.tile_size, ground.margin_tiles
    n = ground.side // ground.px_per_tile
    if ground.style == "baked":
        tiles = repr((ts, [[(t.kind, t.orientation) for t in row] for row in m.tiles], ground.margin_tiles))
        return [GroundPiece("baked", hashlib.sha1(tiles.encode()).hexdigest()[:16], n,
                            ground.x0, ground.y0)]
    kinds = np.full((n, n), "floor", dtype=object)  # [row from the south, column] of the square
    pieces = []
    for row in m.tiles:
        for t in row:
            r, c = margin + m.height - 1 - t.j, margin + t.i
            if t.drivable:
                kinds[r, c] = None
                pieces.append(GroundPiece(*tile_look(t), 1, t.i * ts, (m.height - 1 - t.j) * ts))
            else:
                kinds[r, c] = t.kind
    span = 1 << (n.bit_length() - 1)
    while span >= 1:
        for r in range(0, n - span + 1, span):
            for c in range(0, n - span + 1, span):
                kind = kinds[r, c]
                if kind is not None and (kinds[r:r + span, c:c + span] == kind).all():
                    kinds[r:r + span, c:c + span] = None
                    pieces.append(GroundPiece(kind, "-", span, ground.x0 + c * ts, ground.y0 + r * ts))
        span //= 2
    return pieces


def piece_look(piece: GroundPiece, px_per_tile: int, tile_size: float) -> tuple:
    """What fixes a piece body's texture and size (its key in the body pool)."""
    return ("ground", piece.kind, piece.orientation, piece.span, px_per_tile, tile_size)


class GroundShapes:
    """Visual shapes of ground pieces in the process's client, one per look, made on first use.

    Each texture is written once as PNG + MTL, and each piece size as an OBJ naming it
    (a mesh that carries its texture: changeVisualShape(textureUniqueId=...) textures the
    wrong instance in the EGL plugin). The files stay while the process runs: the EGL plugin
    caches a mesh by file name, so a name is never reused for other contents.
    """

    generation: int | None = None
    shapes: dict[tuple, int] = {}

    @classmethod
    def shape(cls, look: tuple, ground: GroundTexture) -> int:
        """The visual shape of a piece of this look (`ground`: the map's, for a baked texture)."""
        if cls.generation != SharedClient.generation:
            cls.generation, cls.shapes = SharedClient.generation, {}
        if look not in cls.shapes:
            cls.shapes[look] = cls._make(*look[1:], ground)
        return cls.shapes[look]

    @staticmethod
    def _make(kind: str, orientation: str, span: int, px_per_tile: int, tile_size: float,
              ground: GroundTexture) -> int:
        folder = Path(SharedClient.files_dir())
        folder.mkdir(parents=True, exist_ok=True)  # again, if something removed it since
        stem = f"tile_{kind}_{orientation.replace('-', 'any')}_{px_per_tile}"
        png = folder / f"{stem}.png"
        if not png.exists():
            # pybullet samples texture row 0 at the quad's south edge (v = 0) in both
            # backends, while tile textures keep row 0 north: flip once here.
            image = ground.image if kind == "baked" else tile_texture(kind, orientation, px_per_tile)
            if not cv2.imwrite(str(png), cv2.cvtColor(np.ascontiguousarray(image[::-1]),
                                                      cv2.COLOR_RGB2BGR)):
                raise OSError(f"could not write the ground texture {png}")
            (folder / f"{stem}.mtl").write_text(
                f"newmtl ground\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\nmap_Kd {stem}.png\n")
        obj = folder / f"{stem}_x{span}.obj"
        if not obj.exists():
            s = 1 if kind == "baked" else span  # uv counts tiles: TinyRenderer repeats the texture
            obj.write_text(f"mtllib {stem}.mtl\nusemtl ground\n"
                           "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                           f"vt 0 {s}\nvt {s} {s}\nvt {s} 0\nvt 0 0\nvn 0 0 1\n"
                           "f 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n")
        size = span * tile_size
        return SharedClient.client.createVisualShape(p.GEOM_MESH, fileName=str(obj),
                                                     meshScale=[size, size, 1])
