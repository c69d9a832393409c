"""Shipped and generated maps: list them, draw one top-down, write seeded ones to a folder.

    duckdrive maps list                                 # shipped maps and the generated splits
    duckdrive maps show map=test:1000003+junctions      # OUT/test_1000003+junctions.png
    duckdrive maps show map=path/to/map.yaml out=figs
    duckdrive maps generate split=test count=20 out=maps/test

The action may come first, as above, or as `action=show`; the rest are Hydra overrides of
conf/maps.yaml. Generated maps are driving/world/generate.py's.
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

import cv2
import hydra
import numpy as np
from omegaconf import DictConfig

from driving.commands import CONFIG_PATH
from driving.commands.help import explained
from driving.files import atomic_write, write_text
from driving.sim.textures import ground_texture
from driving.sim.topdown import TopDown
from driving.world.generate import (
    SIZE_RANGE,
    SIZE_RANGE_INTERSECTIONS,
    SPLITS,
    TEST_SHARE,
    MapSpec,
    load_named,
    to_yaml,
    validate,
)
from driving.world.lanes import geometry
from driving.world.map import Map, available_maps, load_map

log = logging.getLogger("maps")

ACTIONS = ("list", "show", "generate")
OBJECT_COLOURS = {"duckie": (250, 210, 40), "cone": (255, 120, 20), "tree": (20, 90, 30),
                  "house": (170, 60, 50), "sign": (240, 240, 240), "duckiebot": (40, 80, 200),
                  "barrier": (230, 230, 230)}  # RGB; other kinds are drawn grey
LANE_COLOUR = (80, 200, 255)


def describe(m: Map) -> str:
    kinds = sorted({t.kind for t in m.drivable_tiles()})
    return (f"{m.width} x {m.height} tiles, {len(m.drivable_tiles())} drivable "
            f"({', '.join(kinds)}), {len(m.objects)} objects")


def list_maps() -> str:
    lines = ["shipped maps (driving/world/maps):"]
    width = max(map(len, available_maps()))
    lines += [f"  {name:<{width}}  {describe(load_map(name))}" for name in available_maps()]
    lines += ["", "generated maps (driving/world/generate.py), named SPLIT:SEED[+options]:"]
    lines += [f"  {split:<5}  seeds {lo:,} .. {hi - 1:,}" for split, (lo, hi) in SPLITS.items()]
    lines += [f"  road shapes (up to shifts, turns and mirrors) are split too: {TEST_SHARE:.0%} are "
              "test-only, the rest train-only",
              f"  options: +WLO-WHIxHLO-HHI (tiles, default {SIZE_RANGE[0]}-{SIZE_RANGE[1]} a side; "
              f"with junctions {SIZE_RANGE_INTERSECTIONS[0]}-{SIZE_RANGE_INTERSECTIONS[1]}), "
              "+junctions (3-way and 4-way), +no-objects",
              "  e.g. train:0, test:1000003, test:1000004+junctions, train:5+6-8x6-8+no-objects"]
    return "\n".join(lines)


def draw_map(m: Map, px_per_tile: int, lanes: bool = True) -> np.ndarray:
    """The map top-down as an RGB image: the baked ground texture (as the camera sees it),
    object footprints, and the right-lane centres with an arrow along each."""
    margin = 1
    ground = ground_texture(m, px_per_tile, margin)
    ts, (w, h) = m.tile_size, (m.width, m.height)
    # The texture is square; keep the map and a quarter tile around it.
    x0, y0 = -0.25 * ts, (h + 0.25) * ts
    c0, r0 = np.round(ground.world_to_px(np.array([x0, y0]))).astype(int)
    c1, r1 = np.round(ground.world_to_px(np.array([(w + 0.25) * ts, -0.25 * ts]))).astype(int)
    view = TopDown(ground.image[r0:r1, c0:c1], x0, y0, ground.px_per_m)
    for o in m.objects:
        colour = OBJECT_COLOURS.get(o.base_kind, (150, 150, 150))
        if o.footprint[0] > 0:
            view.polygon(o.corners(), colour)
        view.circle((o.x, o.y), 0.02, (0, 0, 0), thickness=1, min_px=2)
    if lanes:
        g = geometry(m)
        for key in sorted(g.points):
            for pts, tan in zip(g.points[key], g.tangents[key], strict=True):
                view.polyline(pts, LANE_COLOUR)
                mid, t = pts[len(pts) // 2], tan[len(pts) // 2]
                normal = np.array([-t[1], t[0]])
                tip, size = mid + 0.04 * t, 0.05
                view.polygon([tip, tip - size * t + 0.5 * size * normal,
                              tip - size * t - 0.5 * size * normal], LANE_COLOUR)
    return view.image


def file_name(name: str) -> str:
    """A map's name as a file name: path separators and ':' become '_'."""
    return Path(name).stem if name.endswith((".yaml", ".yml")) else name.replace(":", "_").replace("/", "_")


def show(cfg: DictConfig) -> Path:
    m = load_named(str(cfg.map))
    image = draw_map(m, int(cfg.px_per_tile), bool(cfg.lanes))
    ok, png = cv2.imencode(".png", cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    if not ok:
        raise RuntimeError(f"could not encode the PNG of map {cfg.map!r}")
    path = Path(cfg.out) / f"{file_name(str(cfg.map))}.png"
    atomic_write(path, lambda f: f.write(png.tobytes()))
    log.info("%s: %s -> %s", m.name, describe(m), path)
    return path


def generate(cfg: DictConfig) -> list[Path]:
    size = {k: None if cfg[k] is None else tuple(int(v) for v in cfg[k]) for k in ("width", "height")}
    spec = MapSpec(str(cfg.split), intersections=bool(cfg.intersections), objects=bool(cfg.objects),
                   **size)
    first = SPLITS[spec.split][0] if cfg.first_seed is None else int(cfg.first_seed)
    out, paths = Path(cfg.out), []
    for seed in range(first, first + int(cfg.count)):
        name = spec.name(seed)
        data = spec.generate(seed)
        validate(data, name)
        comment = (f"{name}: generated by `duckdrive maps generate` (driving/world/generate.py)\n"
                   f"generate_map({seed}, size={spec.size}, intersections={spec.intersections}, "
                   f"objects={spec.objects})")
        paths.append(write_text(out / f"{file_name(name)}.yaml", to_yaml(data, comment)))
    log.info("wrote %d %s maps (seeds %d .. %d) to %s", len(paths), spec.split, first,
             first + int(cfg.count) - 1, out)
    return paths


@explained("maps")
@hydra.main(config_path=CONFIG_PATH, config_name="maps", version_base="1.3")
def run(cfg: DictConfig) -> None:
    if cfg.action == "list":
        print(list_maps())
    elif cfg.action == "show":
        print(show(cfg))
    elif cfg.action == "generate":
        for path in generate(cfg):
            print(path)
    else:
        raise ValueError(f"maps: unknown action {cfg.action!r} (use {' | '.join(ACTIONS)})")


def main() -> None:
    """`maps ACTION [OVERRIDES]`: the action given first becomes the override action=ACTION."""
    if len(sys.argv) > 1 and sys.argv[1] in ACTIONS:
        sys.argv = [sys.argv[0], f"action={sys.argv[1]}", *sys.argv[2:]]
    run()
