"""Property: whatever a map file holds, the loader returns a Map or raises a MapError naming
the file; nothing else escapes, nothing hangs, and one parse allocates under 64 MB.

Mutations of real maps (the shipped ones, gym-duckietown's style, the community cases):
fields removed, types swapped, values out of range, NaN/inf, huge sizes.
"""

from __future__ import annotations

import copy
import math
import tracemalloc
import warnings
from pathlib import Path

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from driving.world.map import MAPS_DIR, MapError, parse_map

EXAMPLES = 1000
PEAK_BYTES = 64 << 20
DATA = Path(__file__).parent / "data"
BASES = {p.stem: yaml.safe_load(p.read_text()) for p in
         sorted(MAPS_DIR.glob("*.yaml")) + [DATA / "gd_style.yaml"]
         + sorted((DATA / "community").glob("*.yaml"))}

NASTY = st.one_of(
    st.sampled_from([None, True, False, 0, -1, 1, 7, 0.0, -0.5, 1e9, -1e9, 1e308,
                     math.nan, math.inf, -math.inf, "", "abc", "straight/N", "grass/Q",
                     "4way", [], {}, [1, 2], [0.5, 0.5], [1.5, 2.5, 0], [[1, 2, 3], 0.5],
                     {"~SE2Transform": {"p": [1, 1], "theta_deg": 30}},
                     {"tile": [0, 0], "slot": 3}, {"tile": [1.5, "a"]}, "checkerboard",
                     "floor_tag", "sign_stop"]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-10**12, max_value=10**12),
    st.text(max_size=12),
)


def _paths(node, prefix=()):
    """Every place in the document a mutation can touch."""
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node[:8]):
            yield from _paths(v, prefix + (i,))


def _mutate(doc, path, how: str, value, n: int):
    if not path:
        return value if how == "replace" else doc
    parent = doc
    for key in path[:-1]:
        parent = parent[key]
    key = path[-1]
    if how == "delete":
        del parent[key]
    elif how == "replace":
        parent[key] = value
    elif how == "grow" and isinstance(parent[key], list) and 0 < len(parent[key]) * n <= 2 * 10**6:
        parent[key] = parent[key] * n  # huge sizes, cheaply (shared references)
    elif how == "wrap":
        parent[key] = [parent[key]]
    return doc


@st.composite
def mutated_maps(draw):
    name = draw(st.sampled_from(sorted(BASES)))
    doc = copy.deepcopy(BASES[name])
    for _ in range(draw(st.integers(1, 4))):
        paths = list(_paths(doc))
        path = draw(st.sampled_from(paths))
        how = draw(st.sampled_from(["delete", "replace", "replace", "grow", "wrap"]))
        n = draw(st.sampled_from([2, 50, 1001, 10**6]))
        doc = _mutate(doc, path, how, copy.deepcopy(draw(NASTY)), n)
    return name, doc


def test_mutated_maps_load_or_raise_a_map_error_naming_the_file():
    seen = {"n": 0, "errors": 0}

    @settings(max_examples=EXAMPLES, deadline=2000, database=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(mutated_maps())
    def check(case):
        name, doc = case
        path = f"fuzz/{name}.yaml"
        seen["n"] += 1
        tracemalloc.start()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                parse_map(doc, path, name)
        except MapError as e:
            seen["errors"] += 1
            assert path in str(e), str(e)
        finally:
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
        assert peak < PEAK_BYTES, f"{peak >> 20} MB for one parse"

    check()
    assert seen["n"] >= EXAMPLES and 0 < seen["errors"] < seen["n"]
