"""Property: whatever a map file holds, the loader returns a Map or raises a MapError naming
the file; nothing else escapes, nothing hangs, and one parse allocates under 64 MB.

Mutations of real maps (the shipped ones, gym-duckietown's style, the community cases), at two
levels: the loaded document (fields removed, types swapped, values out of range, NaN/inf, huge
sizes) and the file's text (YAML tags, anchors and aliases, deep nesting, stray syntax, cut
files, bytes that are not UTF-8).
"""

from __future__ import annotations

import copy
import datetime
import math
import re
import tracemalloc
import warnings
from pathlib import Path

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from driving.world.map import MAPS_DIR, MapError, load_map_yaml, parse_map

EXAMPLES = 1000
PEAK_BYTES = 64 << 20
DATA = Path(__file__).parent / "data"
FILES = (sorted(MAPS_DIR.glob("*.yaml")) + [DATA / "gd_style.yaml"]
         + sorted((DATA / "community").glob("*.yaml")))
BASES = {p.stem: yaml.safe_load(p.read_text()) for p in FILES}
TEXTS = {p.stem: p.read_text() for p in FILES}

NASTY = st.one_of(
    st.sampled_from([None, True, False, 0, -1, 1, 7, 0.0, -0.5, 1e9, -1e9, 1e308,
                     math.nan, math.inf, -math.inf, "", "abc", "straight/N", "grass/Q",
                     "4way", [], {}, [1, 2], [0.5, 0.5], [1.5, 2.5, 0], [[1, 2, 3], 0.5],
                     {"~SE2Transform": {"p": [1, 1], "theta_deg": 30}},
                     {"tile": [0, 0], "slot": 3}, {"tile": [1.5, "a"]}, "checkerboard",
                     "floor_tag", "sign_stop",
                     # what YAML's own tags build: 400 nines (!!int), !!timestamp, !!binary,
                     # !!set, !!omap
                     10**400, -10**400, datetime.date(2020, 1, 1), b"\x00grass", {1, 2},
                     [("a", 1), ("b", 2)], (0, 0)]),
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


# Snippets that reach every corner of PyYAML: its tags (a bad value for each), anchors and
# aliases (undefined, recursive, repeated, merged), nesting, document markers, stray syntax,
# characters YAML refuses and numbers past Python's limits.
SNIPPETS = [
    "!!int ", "!!float ", "!!bool ", "!!null ", "!!str ", "!!timestamp ", "!!binary ", "!!set ",
    "!!omap ", "!!pairs ", "!!seq ", "!!map ", "!!merge ", "!!value ", "!!python/tuple ",
    "!!python/object/apply:os.system ", "!duckie ", "!<tag:yaml.org,2002:int> ",
    "&a ", "&b ", "*a", "*b", "*a, *a, *a, *a", "&a [*a]", "<<: *a", "<<: [*a, *b]", "? ",
    "[" * 40, "[" * 2000, "{" * 40, "[", "]", "{", "}", ":", ": ", ", ", "- ", "-", "|", ">",
    "'", '"', "\\", "#", "\t", "\n", "\n  ", "---\n", "...\n", "%YAML 1.1\n", "%TAG ! !x\n",
    "\x00", "\x07", "\ufeff", "\ud7ff", "9" * 400, "9" * 5000, "1e999", ".nan", "0x", "0o9",
    "0b2", "1:2:3", "2020-13-45", "2020-01-01 25:00:00", "1_000", "~", "null", "yes", "grass",
]


TAGS = [snippet for snippet in SNIPPETS if snippet.startswith("!")]
NODE_START = re.compile(r"[\[{]|, |: |- |^", re.MULTILINE)


@st.composite
def mutated_texts(draw):
    """A map file's bytes with 1 to 4 edits: snippets inserted anywhere, a tag before a node,
    a slice cut, a line repeated, a byte changed."""
    name = draw(st.sampled_from(sorted(TEXTS)))
    text = TEXTS[name]
    if draw(st.booleans()):  # the same document in flow style: edits land inside its nesting
        text = yaml.safe_dump(BASES[name], default_flow_style=True)
    for _ in range(draw(st.integers(1, 4))):
        at = draw(st.integers(0, len(text)))
        how = draw(st.sampled_from(["insert", "insert", "tag", "tag", "cut", "repeat"]))
        if how == "tag":  # every tag on every kind of node: a key, a value, a list, a map
            at = draw(st.sampled_from([m.end() for m in NODE_START.finditer(text)]))
            text = text[:at] + draw(st.sampled_from(TAGS)) + text[at:]
        elif how == "insert":
            snippet = draw(st.one_of(st.sampled_from(SNIPPETS), st.text(max_size=6)))
            text = text[:at] + snippet + text[at:]
        elif how == "cut":
            text = text[:at] + text[at + draw(st.integers(1, 40)):]
        else:  # a line repeated: huge sections, duplicate keys and anchors
            start = text.rfind("\n", 0, at) + 1
            end = text.find("\n", at) + 1 or len(text)
            text = text[:start] + text[start:end] * draw(st.sampled_from([2, 50, 5000])) + text[end:]
    raw = text.encode("utf-8", "surrogatepass")
    if draw(st.booleans()) and raw:
        k = draw(st.integers(0, len(raw) - 1))
        raw = raw[:k] + bytes([draw(st.integers(0, 255))]) + raw[k + 1:]
    return name, raw


def test_mutated_map_files_load_or_raise_a_map_error_naming_the_file():
    """Time is bounded by the deadline; memory by tests/test_map_limits.py's hostile files
    (tracing every example here would slow PyYAML past the deadline)."""
    seen = {"n": 0, "errors": 0}

    @settings(max_examples=EXAMPLES, deadline=2000, database=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(mutated_texts())
    def check(case):
        name, raw = case
        path = f"fuzz/{name}.yaml"
        seen["n"] += 1
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                parse_map(load_map_yaml(raw, path), path, name)
        except MapError as e:
            seen["errors"] += 1
            assert path in str(e), str(e)

    check()
    assert seen["n"] >= EXAMPLES and 0 < seen["errors"] < seen["n"]
