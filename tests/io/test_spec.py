"""Spec loading: format 1, every rule with its location and message, strict YAML, robustness."""

from __future__ import annotations

import math
import textwrap
import time

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from hetform.core.model import Design, Loc, make_formation
from hetform.io import strict_yaml as _yaml
from hetform.io.spec import SPEC_RULES, LoadResult, load_spec, load_spec_text

EXAMPLE = """\
hetform: 1                  # required: format version (integer 1)
name: six-agents            # required: string matching [A-Za-z0-9_.-]+
description: free text      # optional string
dimension: 2                # optional, default 2
agents:                     # required: non-empty mapping of agent id -> agent
  R1: {sensing: distance, position: [5.0, 0.0]}
  R2: {sensing: bearing,  position: [0.0, 0.0]}
  R3: {sensing: bearing}
edges:                      # required: list; `from` measures `to` and controls
  - {from: R1, to: R2, distance: 5.0, gain: 3.0}
  - {from: R2, to: R1, bearing: [1.0, 0.0], gain: 3.0}
  - {from: R1, to: R3, distance: 7.0710678}
  - {from: R2, to: R3, bearing: [0, -1]}
merge:                      # optional: construction order
  - [R1, R2]
  - [R3]
design:
  min_rate: 0.5
  gain_range: [0.1, 100]
"""

HEAD = "hetform: 1\nname: t\n"


def load(body: str, head: str = HEAD) -> LoadResult:
    return load_spec_text(head + textwrap.dedent(body))


def only(result: LoadResult, rule: str):
    """The single finding of ``rule`` (fails if there is none or several)."""
    hits = [f for f in result.findings if f.rule == rule]
    assert len(hits) == 1, result.findings
    return hits[0]


# --------------------------------------------------------------------------- valid specs
def test_example_loads_with_the_right_values():
    r = load_spec_text(EXAMPLE, "six.yaml")
    assert r.ok and r.findings == () and r.path == "six.yaml"
    f = r.formation
    assert f is not None
    assert (f.name, f.description, f.path) == ("six-agents", "free text", "six.yaml")
    assert f.dimension == 2
    assert f.ids == ("R1", "R2", "R3")
    assert [a.sensing for a in f.agents] == ["distance", "bearing", "bearing"]
    assert [a.position for a in f.agents] == [(5.0, 0.0), (0.0, 0.0), None]
    assert [a.loc for a in f.agents] == [Loc(6, 3), Loc(7, 3), Loc(8, 3)]
    e = f.edges
    assert [(x.tail, x.head, x.kind) for x in e] == [
        (0, 1, "distance"),
        (1, 0, "bearing"),
        (0, 2, "distance"),
        (1, 2, "bearing"),
    ]
    assert (e[0].distance, e[0].gain, e[0].bearing) == (5.0, 3.0, None)
    assert (e[1].bearing, e[1].gain) == ((1.0, 0.0), 3.0)
    assert (e[2].distance, e[2].gain) == (7.0710678, None)
    assert e[3].bearing == (0.0, -1.0)
    assert not any(x.derived for x in e)
    assert [x.loc for x in e] == [Loc(10, 5), Loc(11, 5), Loc(12, 5), Loc(13, 5)]
    assert f.merge == ((0, 1), (2,))
    assert f.merge_loc == (Loc(15, 5), Loc(16, 5))
    assert f.design == {"min_rate": 0.5, "gain_range": (0.1, 100.0)}
    assert f.design_targets == Design(min_rate=0.5, gain_range=(0.1, 100.0), quoted_min_gains={})


def test_design_targets_are_the_typed_design_section():
    r = load(
        """\
        agents:
          A: {sensing: distance, position: [0.0, 0.0]}
          B: {sensing: bearing, position: [3.0, 4.0]}
        edges:
          - {from: A, to: B}
          - {from: B, to: A}
        design:
          quoted_min_gains: {A->B: 2}
        """
    )
    assert r.ok, r.findings
    d = r.formation.design_targets
    assert d == Design(min_rate=None, gain_range=None, quoted_min_gains={"A->B": 2.0})
    assert isinstance(d.quoted_min_gains["A->B"], float)
    plain = make_formation([("A", "distance", (0, 0)), ("B", "distance", (1, 0))], [("A", "B")])
    assert plain.design_targets == Design()


def test_bearing_is_normalised_and_constraints_derived_from_positions():
    r = load(
        """\
        agents:
          A: {sensing: distance, position: [0.0, 0.0]}
          B: {sensing: bearing, position: [3.0, 4.0]}
        edges:
          - {from: A, to: B}
          - {from: B, to: A}
          - {from: B, to: A, bearing: [30, 40]}
        """
    )
    # the third edge duplicates B->A: check the first two alone, then normalisation separately
    assert only(r, "spec-duplicate-edge").line == 9
    r = load(
        """\
        agents:
          A: {sensing: distance, position: [0.0, 0.0]}
          B: {sensing: bearing, position: [3.0, 4.0]}
          C: {sensing: bearing}
        edges:
          - {from: A, to: B}
          - {from: B, to: A}
          - {from: C, to: A, bearing: [30, 40]}
        """
    )
    assert r.ok, r.findings
    ab, ba, ca = r.formation.edges
    assert ab.derived and ab.kind == "distance" and ab.distance == 5.0 and ab.bearing is None
    assert ba.derived and ba.bearing == pytest.approx((-0.6, -0.8), abs=1e-15)
    assert not ca.derived and ca.bearing == pytest.approx((0.6, 0.8), abs=1e-15)
    assert r.formation.merge is None and r.formation.design == {}
    assert r.formation.description == "" and r.formation.dimension == 2


def test_block_style_and_quoted_strings_are_accepted():
    r = load(
        """\
        description: |
          A block scalar,
          two lines.
        agents:
          "no":
            sensing: 'distance'
            position:
              - 1.0
              - -2
          "010": {sensing: bearing, position: [+3, -2.0e+0]}
        edges:
          - from: "no"
            to: "010"
            distance: 1.0e+1
          - {from: "010", to: "no"}
        """
    )
    assert r.ok, r.findings
    f = r.formation
    assert f.description == "A block scalar,\ntwo lines.\n"
    assert f.ids == ("no", "010")
    assert f.agents[0].position == (1.0, -2.0)
    assert f.edges[0].distance == 10.0 and f.edges[0].loc == Loc(14, 5)
    assert f.edges[1].bearing == (-1.0, 0.0)


def test_load_spec_reads_a_file(tmp_path):
    p = tmp_path / "six.yaml"
    p.write_text(EXAMPLE, encoding="utf-8")
    r = load_spec(p)
    assert r.ok and r.path == str(p) and r.formation.path == str(p)
    assert r.formation == load_spec_text(EXAMPLE, str(p)).formation


def test_load_spec_accepts_a_utf8_bom(tmp_path):
    p = tmp_path / "bom.yaml"
    p.write_bytes(b"\xef\xbb\xbf" + EXAMPLE.encode())
    r = load_spec(p)
    assert r.ok, r.findings
    assert r.formation.agents[0].loc == Loc(6, 3)
    assert load_spec_text("\ufeff" + EXAMPLE).ok


def test_load_spec_lets_os_errors_propagate(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_spec(tmp_path / "missing.yaml")
    with pytest.raises(IsADirectoryError):
        load_spec(tmp_path)


def test_crlf_line_numbers_are_right():
    text = EXAMPLE.replace("\n", "\r\n").replace("R3: {sensing: bearing}", "R3: {sensing: on}")
    r = load_spec_text(text)
    f = only(r, "yaml-ambiguous")
    assert (f.line, f.column) == (8, 17)
    assert "`on` is read as the boolean true by YAML 1.1 tools" in f.message
    ok = load_spec_text(EXAMPLE.replace("\n", "\r\n"))
    assert ok.ok and [e.loc.line for e in ok.formation.edges] == [10, 11, 12, 13]


# ------------------------------------------------------------------------- encoding
def test_utf16_is_rejected(tmp_path):
    p = tmp_path / "u16.yaml"
    p.write_bytes(EXAMPLE.encode("utf-16"))  # with a byte-order mark
    r = load_spec(p)
    f = only(r, "spec-encoding")
    assert (f.line, f.column) == (1, 1) and r.formation is None
    assert f.message == "the file is UTF-16 encoded; save the file as UTF-8"
    p.write_bytes(EXAMPLE.encode("utf-16-le"))  # no mark: NUL bytes
    f = only(load_spec(p), "spec-encoding")
    assert "NUL bytes" in f.message and (f.line, f.column) == (1, 2)


def test_invalid_utf8_is_rejected_with_its_location(tmp_path):
    p = tmp_path / "latin1.yaml"
    p.write_bytes(EXAMPLE.replace("free text", "caf\u00e9").encode("latin-1"))
    f = only(load_spec(p), "spec-encoding")
    assert (f.line, f.column) == (3, 17)
    assert f.message == "byte 0xe9 is not valid UTF-8; save the file as UTF-8"


def test_control_characters_are_rejected():
    f = only(load_spec_text("hetform: 1\nname: a\x07b\n"), "spec-encoding")
    assert (f.line, f.column) == (2, 8)
    assert "control character U+0007" in f.message and "remove it" in f.message
    f = only(load_spec_text("hetform: 1\r\nname: a\x00\n"), "spec-encoding")
    assert (f.line, f.column) == (2, 8) and "NUL character" in f.message


# ------------------------------------------------------------- every rule, located
AGENTS_AB = """\
agents:
  A: {sensing: distance, position: [0.0, 0.0]}
  B: {sensing: bearing, position: [1.0, 0.0]}
"""

RULE_CASES = [
    # (id, full text, rule, line, column, message fragment)
    ("empty", "", "spec-empty", 1, 1, "the file is empty; a spec starts with `hetform: 1`"),
    ("comments", "# only\n# comments\n", "spec-empty", 1, 1, "the file is empty"),
    ("bare-dashes", "---\n", "spec-empty", 1, 1, "the file is empty"),
    ("top-list", "- a\n- b\n", "spec-type", 1, 1, "a spec is a mapping of keys"),
    ("top-scalar", "hello\n", "spec-type", 1, 1, 'this file holds the string "hello"'),
    (
        "tab",
        "hetform: 1\nagents:\n\tA: {}\n",
        "yaml-syntax",
        3,
        1,
        "indent with spaces, not tabs",
    ),
    (
        "unclosed",
        "hetform: 1\nname: t\nagents: {A: {sensing: distance}\nedges: []\n",
        "yaml-syntax",
        4,
        1,
        "(while parsing a flow mapping that starts at line 3, column 9); close the mapping "
        "with `}`",
    ),
    (
        "unclosed-list",
        "hetform: 1\nmerge: [[A, B]\n",
        "yaml-syntax",
        3,
        1,
        "close the list with `]`",
    ),
    (
        "multi-doc",
        HEAD + AGENTS_AB + "edges: []\n---\nhetform: 1\n",
        "yaml-multi-document",
        7,
        1,
        "a second YAML document starts here; a spec file holds one document",
    ),
    (
        "depth",
        "a: " + "[" * 1000,
        "yaml-depth",
        1,
        67,
        "the YAML nests deeper than 64 levels",
    ),
    (
        "no-version",
        "name: t\n" + AGENTS_AB + "edges: []\n",
        "spec-missing-key",
        1,
        1,
        "the format version is missing; add `hetform: 1` as the first line",
    ),
    (
        "version-2",
        "hetform: 2\nname: t\n",
        "spec-version",
        1,
        10,
        "format version 2 is not supported; this hetform reads version 1",
    ),
    (
        "version-quoted",
        'hetform: "1"\nname: t\n' + AGENTS_AB + "edges: []\n",
        "spec-type",
        1,
        10,
        'the format version `hetform` is the quoted string "1"; remove the quotes: 1',
    ),
    (
        "no-name",
        "hetform: 1\n" + AGENTS_AB + "edges: []\n",
        "spec-missing-key",
        1,
        1,
        "the spec has no `name`; add e.g. `name: my-formation`",
    ),
    (
        "bad-name",
        "hetform: 1\nname: six agents!\n" + AGENTS_AB + "edges: []\n",
        "spec-value",
        2,
        7,
        'the name "six agents!" may only contain letters, digits, `_`, `.` and `-`; '
        "write e.g. `name: six-agents`",
    ),
    (
        "dimension-3",
        HEAD + "dimension: 3\n" + AGENTS_AB + "edges: []\n",
        "spec-dimension",
        3,
        12,
        "dimension 3 is not supported yet; only 2",
    ),
    (
        "unknown-top-key",
        HEAD + "agent:\n  A: {sensing: distance}\nedges: []\nagents: {A: {sensing: distance}}\n",
        "spec-unknown-key",
        3,
        1,
        'unknown key "agent" in the top level; did you mean `agents`?',
    ),
    (
        "unknown-agent-key",
        HEAD + "agents:\n  A: {sensing: distance, positon: [0.0, 0.0]}\nedges: []\n",
        "spec-unknown-key",
        4,
        26,
        'unknown key "positon" in agent A; did you mean `position`? '
        "(the keys are: sensing, position)",
    ),
    (
        "unknown-design-key",
        HEAD + AGENTS_AB + "edges: []\ndesign: {min_rate: 1.0, colour: red}\n",
        "spec-unknown-key",
        7,
        25,
        'unknown key "colour" in `design`; the keys are: min_rate, gain_range',
    ),
    (
        "missing-edges",
        HEAD + AGENTS_AB,
        "spec-missing-key",
        1,
        1,
        "the spec has no `edges`; add a list of edges",
    ),
    (
        "missing-sensing",
        HEAD + "agents:\n  A: {position: [0.0, 0.0]}\nedges: []\n",
        "spec-missing-key",
        4,
        6,
        "agent A has no `sensing`; add `sensing: distance` or `sensing: bearing`",
    ),
    (
        "missing-to",
        HEAD + AGENTS_AB + "edges:\n  - {from: A, distance: 1.0}\n",
        "spec-missing-key",
        7,
        5,
        "edge 1 has no `to`; add `to: <agent id>` (the measured agent)",
    ),
    (
        "bad-sensing",
        HEAD + "agents:\n  A: {sensing: distnce}\nedges: []\n",
        "spec-value",
        4,
        16,
        'the sensing of agent A must be `distance` or `bearing`, got "distnce"; '
        "did you mean `distance`?",
    ),
    (
        "agents-list",
        HEAD + "agents:\n  - A\nedges: []\n",
        "spec-type",
        4,
        3,
        "`agents` must be a mapping of agent id to agent, e.g. `R1: {sensing: distance}`, "
        "got a list",
    ),
    (
        "agents-empty",
        HEAD + "agents: {}\nedges: []\n",
        "spec-value",
        3,
        9,
        "`agents` is empty; list at least one agent",
    ),
    (
        "agent-scalar",
        HEAD + "agents:\n  A: distance\nedges: []\n",
        "spec-type",
        4,
        6,
        'agent A must be a mapping such as `{sensing: distance}`, got the string "distance"',
    ),
    (
        "agent-id-arrow",
        HEAD + 'agents:\n  "A->B": {sensing: distance}\nedges: []\n',
        "spec-value",
        4,
        3,
        'the agent id "A->B" must be non-empty, without `->`',
    ),
    (
        "position-3",
        HEAD + "agents:\n  A: {sensing: distance, position: [1.0, 2.0, 3.0]}\nedges: []\n",
        "spec-value",
        4,
        36,
        "the position of agent A must have 2 numbers [x, y] (the dimension is 2), got 3",
    ),
    (
        "position-inf",
        HEAD + "agents:\n  A: {sensing: distance, position: [.inf, 2.0]}\nedges: []\n",
        "spec-value",
        4,
        37,
        "x in the position of agent A: `.inf` is not a finite number; write a finite number",
    ),
    (
        "edges-mapping",
        HEAD + AGENTS_AB + "edges: {A: B}\n",
        "spec-type",
        6,
        8,
        "`edges` must be a list of edges",
    ),
    (
        "edge-scalar",
        HEAD + AGENTS_AB + "edges:\n  - A->B\n",
        "spec-type",
        7,
        5,
        "edge 1 must be a mapping such as `{from: A, to: B, distance: 1.0}`",
    ),
    (
        "unknown-agent",
        HEAD + AGENTS_AB + "edges:\n  - {from: A, to: Bee, distance: 1.0}\n",
        "spec-unknown-agent",
        7,
        19,
        "edge 1: `to: Bee` names no agent; the agents are A, B (every agent must be declared",
    ),
    (
        "unknown-agent-merge",
        HEAD + AGENTS_AB + "edges: []\nmerge: [[A, B], [Z]]\n",
        "spec-unknown-agent",
        7,
        18,
        "merge item 2: `Z` names no agent; the agents are A, B",
    ),
    (
        "self-loop",
        HEAD + AGENTS_AB + "edges:\n  - {from: A, to: A, distance: 1.0}\n",
        "spec-self-loop",
        7,
        5,
        "edge A->A is a self-loop; an agent cannot measure itself: change `to`",
    ),
    (
        "duplicate-edge",
        HEAD + AGENTS_AB + "edges:\n  - {from: A, to: B, distance: 1.0}\n  - {from: B, to: A}\n"
        "  - from: A\n    to: B\n    distance: 2.0\n",
        "spec-duplicate-edge",
        9,
        5,
        "edge A->B is given twice (first at line 7, column 5); remove one of them",
    ),
    (
        "kind-distance-on-bearing",
        HEAD + AGENTS_AB + "edges:\n  - {from: B, to: A, distance: 5.0}\n",
        "spec-constraint-kind",
        7,
        22,
        "B senses bearing, so edge B->A needs `bearing: [x, y]`, not `distance`",
    ),
    (
        "kind-bearing-on-distance",
        HEAD + AGENTS_AB + "edges:\n  - {from: A, to: B, bearing: [1, 0]}\n",
        "spec-constraint-kind",
        7,
        22,
        "A senses distance, so edge A->B needs `distance: <number>`, not `bearing`",
    ),
    (
        "kind-missing-no-positions",
        HEAD + "agents:\n  A: {sensing: distance}\n  B: {sensing: bearing, position: [1.0, 0.0]}\n"
        "edges:\n  - {from: A, to: B}\n",
        "spec-constraint-kind",
        7,
        5,
        "edge A->B gives no distance; A senses distance, so write `distance: <number>` "
        "(or give A a `position` to derive it)",
    ),
    (
        "coincident",
        HEAD + "agents:\n  A: {sensing: distance, position: [1.0, 1.0]}\n"
        "  B: {sensing: bearing, position: [1.0, 1.0]}\nedges:\n  - {from: B, to: A}\n",
        "spec-value",
        7,
        5,
        "agents B and A have the same position, so edge B->A has no bearing to derive",
    ),
    (
        "negative-distance",
        HEAD + AGENTS_AB + "edges:\n  - {from: A, to: B, distance: -1.5}\n",
        "spec-value",
        7,
        32,
        "the distance of edge A->B must be > 0, got -1.5; write a positive number",
    ),
    (
        "zero-gain",
        HEAD + AGENTS_AB + "edges:\n  - {from: A, to: B, gain: 0}\n",
        "spec-value",
        7,
        28,
        "the gain of edge A->B must be > 0, got 0",
    ),
    (
        "zero-bearing",
        HEAD + AGENTS_AB + "edges:\n  - {from: B, to: A, bearing: [0, 0.0]}\n",
        "spec-value",
        7,
        31,
        "the bearing of edge B->A is [0, 0], which has no direction; write a nonzero [x, y] "
        "pointing from B towards A",
    ),
    (
        "bearing-3d",
        HEAD + AGENTS_AB + "edges:\n  - {from: B, to: A, bearing: [0.0, 1.0, 0.0]}\n",
        "spec-value",
        7,
        31,
        "the bearing of edge B->A must have 2 numbers [x, y]",
    ),
    (
        "merge-missing",
        HEAD + AGENTS_AB + "  C: {sensing: bearing}\nedges: []\nmerge:\n  - [A, B]\n",
        "spec-merge",
        9,
        3,
        "`merge` does not list C; every agent must appear exactly once: add it to an item",
    ),
    (
        "merge-twice",
        HEAD + AGENTS_AB + "edges: []\nmerge: [[A, B], [A]]\n",
        "spec-merge",
        7,
        18,
        "agent A is listed twice in `merge` (first at line 7, column 10)",
    ),
    (
        "merge-empty-item",
        HEAD + AGENTS_AB + "edges: []\nmerge: [[A, B], []]\n",
        "spec-merge",
        7,
        17,
        "merge item 2 is empty; list the agents that join at this step",
    ),
    (
        "merge-small-core",
        HEAD + AGENTS_AB + "edges: []\nmerge: [[A], [B]]\n",
        "spec-merge",
        7,
        9,
        "the first merge item is the core and needs at least 2 agents, e.g. `[R1, R2]`",
    ),
    (
        "merge-empty",
        HEAD + AGENTS_AB + "edges: []\nmerge: []\n",
        "spec-merge",
        7,
        8,
        "`merge` is empty; remove it or list the construction order",
    ),
    (
        "merge-flat",
        HEAD + AGENTS_AB + "edges: []\nmerge: [[A, B], C]\n",
        "spec-type",
        7,
        17,
        "merge item 2 must be a list of agent ids, e.g. `[C]`",
    ),
    (
        "design-rate",
        HEAD + AGENTS_AB + "edges: []\ndesign: {min_rate: -0.5}\n",
        "spec-value",
        7,
        20,
        "design.min_rate must be > 0, got -0.5",
    ),
    (
        "design-range",
        HEAD + AGENTS_AB + "edges: []\ndesign:\n  gain_range: [10.0, 1]\n",
        "spec-value",
        8,
        15,
        "design.gain_range must be [lo, hi] with 0 < lo < hi, got [10.0, 1.0]",
    ),
    (
        "duplicate-key-quoted",
        HEAD + '"name": u\n' + AGENTS_AB + "edges: []\n",
        "yaml-duplicate-key",
        3,
        1,
        'duplicate key "name" (first at line 2); YAML keeps only one of them',
    ),
    (
        "duplicate-agent",
        HEAD + AGENTS_AB + "  'A': {sensing: bearing}\nedges: []\n",
        "yaml-duplicate-key",
        6,
        3,
        'duplicate key "A" (first at line 4)',
    ),
    (
        "yes-key",
        HEAD + "yes: 1\n" + AGENTS_AB + "edges: []\n",
        "yaml-ambiguous",
        3,
        1,
        'the key `yes` is read as the boolean true by YAML 1.1 tools; quote it: "yes"',
    ),
    (
        "null-key",
        HEAD + "~: 1\n" + AGENTS_AB + "edges: []\n",
        "yaml-ambiguous",
        3,
        1,
        "a key is `~`, which YAML reads as null; keys must be strings",
    ),
    (
        "complex-key",
        HEAD + "? [a, b]\n: 1\n" + AGENTS_AB + "edges: []\n",
        "spec-type",
        3,
        3,
        "a key must be a string, got a list",
    ),
    (
        "no-as-value",
        HEAD + AGENTS_AB + "  C: {sensing: no}\nedges: []\n",
        "yaml-ambiguous",
        6,
        16,
        "the sensing of agent C: `no` is read as the boolean false by YAML 1.1 tools; "
        'quote it: "no"',
    ),
    (
        "1e3",
        HEAD + AGENTS_AB + "edges:\n  - {from: A, to: B, distance: 1e3}\n",
        "yaml-ambiguous",
        7,
        32,
        "the distance of edge A->B: YAML 1.1 reads `1e3` as a string; write 1000.0 or 1.0e+3",
    ),
    (
        "quoted-number",
        HEAD + AGENTS_AB + "edges:\n  - {from: A, to: B, distance: '2.5'}\n",
        "spec-type",
        7,
        32,
        'the distance of edge A->B is the quoted string "2.5"; remove the quotes: 2.5',
    ),
    (
        "tag-python",
        HEAD + "agents: !!python/object/apply:os.system [echo hi]\nedges: []\n",
        "yaml-tag",
        3,
        9,
        "found the tag `!!python/object/apply:os.system`; tags are not allowed in a spec",
    ),
    (
        "tag-str",
        "hetform: 1\nname: !!str t\n" + AGENTS_AB + "edges: []\n",
        "yaml-tag",
        2,
        7,
        "found the tag `!!str`; tags are not allowed",
    ),
    (
        "tag-local",
        HEAD + AGENTS_AB + "edges: !foo []\n",
        "yaml-tag",
        6,
        8,
        "found the tag `!foo`",
    ),
    (
        "alias",
        HEAD + "agents:\n  A: {sensing: distance}\n  B: *x\nedges: []\n",
        "yaml-alias",
        5,
        6,
        "found the alias `*x`; anchors and aliases are not supported; write the value out",
    ),
]


@pytest.mark.parametrize(
    ("text", "rule", "line", "column", "message"),
    [c[1:] for c in RULE_CASES],
    ids=[c[0] for c in RULE_CASES],
)
def test_rule_is_reported_at_its_node(text, rule, line, column, message):
    r = load_spec_text(text)
    assert not r.ok and r.formation is None
    hits = [f for f in r.findings if f.rule == rule and (f.line, f.column) == (line, column)]
    assert hits, r.findings
    assert any(message in f.message for f in hits), [f.message for f in hits]
    assert all(f.severity == "error" for f in r.findings)


def test_every_rule_is_tested_and_described():
    # spec-encoding has its own tests above (it needs bytes or control characters);
    # spec-unreadable, spec-too-large (tests/integration/test_bad_corpus.py) and ignore-unknown-rule
    # (tests/analyses/test_config.py) are not findings of the loader but of reading and configuring
    assert {c[2] for c in RULE_CASES} == set(SPEC_RULES) - {
        "spec-encoding",
        "spec-unreadable",
        "spec-too-large",
        "ignore-unknown-rule",
    }
    assert all(isinstance(d, str) and d for d in SPEC_RULES.values())


def test_findings_are_sorted_and_collected_in_one_pass():
    r = load(
        """\
        agents:
          A: {sensing: distance}
          B: {sensing: bearing}
        edges:
          - {from: A, to: B, distance: -1.0}
          - {from: B, to: A, distance: 2.0}
          - {from: C, to: A, bearing: [1.0, 0.0]}
          - {from: A, to: A, distance: 1.0}
        extra: 1
        """
    )
    assert [f.rule for f in r.findings] == [
        "spec-value",
        "spec-constraint-kind",
        "spec-unknown-agent",
        "spec-self-loop",
        "spec-unknown-key",
    ]
    assert [f.line for f in r.findings] == [7, 8, 9, 10, 11]
    assert r.findings == tuple(sorted(r.findings, key=lambda f: (f.line, f.column)))


def test_other_format_versions_are_not_checked_further():
    r = load_spec_text("hetform: 2\nname: t\nnew_section: {}\n")
    assert [f.rule for f in r.findings] == ["spec-version"]
    assert r.findings[0].message == (
        "format version 2 is not supported; this hetform reads version 1 (write `hetform: 1`)"
    )


def test_integer_keys_are_rejected():
    f = only(load("agents:\n  1: {sensing: distance}\nedges: []\n"), "yaml-ambiguous")
    assert (f.line, f.column) == (4, 3)
    assert f.message == 'the key `1` is read as a number by YAML tools; quote it: "1"'


def test_dimension_must_be_an_integer():
    f = only(load(AGENTS_AB + "edges: []\n", HEAD + "dimension: 2.0\n"), "spec-type")
    assert f.message == "the dimension must be an integer; write 2" and f.line == 3


# ------------------------------------------------------------------- YAML strictness
AMBIGUOUS_STRINGS = [
    "yes", "No", "ON", "off", "y", "N", "true", "False", "yEs", "null", "NULL", "~",
    "10", "-3", "1.5", "010", "0x1F", "0o17", "0b101", "1_000", "12:30", "1e3", ".5",
    "2024-01-01", ".inf", "-.Inf", ".nan", "<<", "=",
]  # fmt: skip


@pytest.mark.parametrize("value", AMBIGUOUS_STRINGS)
def test_plain_scalars_yaml_versions_disagree_on_are_not_strings(value):
    r = load(AGENTS_AB + "edges: []\n", HEAD.replace("name: t", f"name: {value}"))
    f = only(r, "yaml-ambiguous")
    assert (f.line, f.column) == (2, 7)
    assert f.message.startswith(f"the name: `{value}` is read as ")
    assert f.message.endswith(f'quote it: "{value}"')
    quoted = load(AGENTS_AB + "edges: []\n", HEAD.replace("name: t", f"name: '{value}'"))
    assert not [x for x in quoted.findings if x.rule == "yaml-ambiguous"]


@pytest.mark.parametrize("value", ["R1", "six-agents", "a.b_c", "1a", "x1e3", "yess", "nan", "-"])
def test_plain_scalars_both_versions_read_as_strings_are_accepted(value):
    r = load_spec_text(
        f"hetform: 1\nname: t\nagents:\n  {value}: {{sensing: distance}}\nedges: []\n"
    )
    assert r.ok, r.findings
    assert r.formation.ids == (value,)


def position_spec(x: str) -> str:
    return "agents:\n  A: {sensing: distance, position: [" + x + ", 0.0]}\nedges: []\n"


NUMBERS = [
    ("1", 1.0), ("+2", 2.0), ("-0", 0.0), ("12", 12.0), ("0.5", 0.5), ("1.0e+3", 1000.0),
    ("2.5E-2", 0.025), ("-1.25", -1.25), ("0.0e+0", 0.0),
]  # fmt: skip


@pytest.mark.parametrize(("text", "value"), NUMBERS)
def test_portable_numbers_are_accepted(text, value):
    r = load(position_spec(text))
    assert r.ok, r.findings
    assert r.formation.agents[0].position == (value, 0.0)


REJECTED_NUMBERS = [
    ("1e3", "yaml-ambiguous", "YAML 1.1 reads `1e3` as a string; write 1000.0 or 1.0e+3"),
    ("1.0e3", "yaml-ambiguous", "YAML 1.1 reads `1.0e3` as a string; write 1000.0 or 1.0e+3"),
    ("2e-7", "yaml-ambiguous", "YAML 1.1 reads `2e-7` as a string; write 2.0e-7"),
    ("010", "yaml-ambiguous", "YAML 1.1 reads `010` as the octal number 8 and YAML 1.2 as 10"),
    ("09", "yaml-ambiguous", "YAML 1.1 reads `09` as a string and YAML 1.2 as 9; write 9"),
    ("0x10", "yaml-ambiguous", "`0x10` is a hexadecimal number; write it in decimal: 16"),
    ("0o17", "yaml-ambiguous", "YAML 1.2 reads `0o17` as an octal number"),
    ("0b11", "yaml-ambiguous", "YAML 1.1 reads `0b11` as a binary number"),
    ("1_000", "yaml-ambiguous", "YAML 1.1 reads `1_000` as 1000 and YAML 1.2 as a string"),
    ("1:30", "yaml-ambiguous", "YAML 1.1 reads `1:30` as a sexagesimal (base 60) number"),
    (".5", "yaml-ambiguous", "write 0.5 (digits on both sides of the dot"),
    ("1.", "yaml-ambiguous", "write 1.0 (digits on both sides of the dot"),
    (".inf", "spec-value", "`.inf` is not a finite number; write a finite number"),
    ("-.inf", "spec-value", "`-.inf` is not a finite number"),
    (".NaN", "spec-value", "`.NaN` is not a finite number"),
    ("1.0e+999", "spec-value", "`1.0e+999` is too large; write a finite number"),
    ("yes", "spec-type", "must be a number; `yes` is read as the boolean true"),
    ("~", "spec-type", "must be a number; `~` is read as null"),
    ("abc", "spec-type", "x in the position of agent A must be a number, got `abc`"),
    ("'3'", "spec-type", 'is the quoted string "3"; remove the quotes: 3'),
]


@pytest.mark.parametrize(("text", "rule", "message"), REJECTED_NUMBERS)
def test_non_portable_numbers_are_rejected(text, rule, message):
    r = load(position_spec(text))
    f = only(r, rule)
    assert (f.line, f.column) == (4, 37)
    assert message in f.message


def test_the_python_yaml_reader_agrees_with_our_numbers():
    # Every accepted number is a float of the same value for PyYAML (YAML 1.1) too.
    for text, value in NUMBERS:
        assert float(yaml.safe_load(text)) == value
    # and the rejected ones really are read differently (or not as numbers) by YAML 1.1
    assert yaml.safe_load("1e3") == "1e3" and yaml.safe_load("010") == 8
    assert yaml.safe_load("1_000") == 1000 and yaml.safe_load("no") is False


def test_alias_bomb_is_rejected_quickly():
    levels = ["a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    for k in range(1, 9):
        prev, cur = chr(ord("a") + k - 1), chr(ord("a") + k)
        levels.append(f"{cur}: &{cur} [" + ", ".join([f"*{prev}"] * 9) + "]")
    text = "\n".join(levels) + "\n"
    start = time.perf_counter()
    r = load_spec_text(text)
    assert time.perf_counter() - start < 1.0
    assert r.formation is None
    alias = [f for f in r.findings if f.rule == "yaml-alias"]
    assert len(alias) == 9 + 8 * 9  # every anchor and alias once, never expanded
    assert (alias[0].line, alias[0].column) == (1, 4)
    assert alias[0].message.startswith("found the anchor `&a`")


def test_deep_nesting_does_not_crash():
    for text in (
        "[" * 1000,
        "[" * 100_000,
        "a:\n" + "".join(" " * k + "- \n" for k in range(2000)),
    ):
        start = time.perf_counter()
        r = load_spec_text(text)
        assert time.perf_counter() - start < 2.0
        assert [f.rule for f in r.findings] == ["yaml-depth"], r.findings[:3]
    f = load_spec_text("{" * 100_000).findings[0]
    assert (f.rule, f.line, f.column) == ("yaml-depth", 1, 65)


def test_pure_python_parser_gives_the_same_findings(monkeypatch):
    texts = [EXAMPLE] + [c[1] for c in RULE_CASES if c[2] != "yaml-syntax"]
    fast = [load_spec_text(t) for t in texts]
    monkeypatch.setattr(_yaml, "_Parser", yaml.SafeLoader)
    slow = [load_spec_text(t) for t in texts]
    for a, b in zip(fast, slow, strict=True):
        assert a.findings == b.findings
        assert a.formation == b.formation
    tab = load_spec_text("hetform: 1\nagents:\n\tA: {}\n").findings[0]
    assert (tab.rule, tab.line, tab.column) == ("yaml-syntax", 3, 1)
    assert tab.message.endswith("indent with spaces, not tabs")


def test_ten_thousand_agents_load_fast():
    n = 10_000
    lines = ["hetform: 1", "name: big", "agents:"]
    lines += [
        f"  A{i}: {{sensing: {'distance' if i % 2 else 'bearing'}, position: [{i}.0, {i % 7}.5]}}"
        for i in range(n)
    ]
    lines.append("edges:")
    lines += [f"  - {{from: A{i}, to: A{i - 1}, gain: 2.0}}" for i in range(1, n)]
    start = time.perf_counter()
    r = load_spec_text("\n".join(lines) + "\n")
    elapsed = time.perf_counter() - start
    assert r.ok and r.formation.n == n and r.formation.m == n - 1
    assert elapsed < 5.0  # about 0.6 s with libyaml


# ------------------------------------------------------------------- properties
@st.composite
def formations(draw):
    n = draw(st.integers(2, 6))
    sensing = draw(st.lists(st.sampled_from(["distance", "bearing"]), min_size=n, max_size=n))
    cells = draw(st.lists(st.tuples(st.integers(-9, 9), st.integers(-9, 9)), min_size=n,
                          max_size=n, unique=True))  # fmt: skip
    pos = [(x / 4.0, y / 4.0) for x, y in cells]
    has_pos = draw(st.lists(st.booleans(), min_size=n, max_size=n))
    pairs = [(i, j) for i in range(n) for j in range(n) if i != j]
    chosen = draw(st.lists(st.sampled_from(pairs), unique=True, max_size=len(pairs)))
    edges = []
    for i, j in chosen:
        explicit = not (has_pos[i] and has_pos[j]) or draw(st.booleans())
        value = None
        if explicit:
            if sensing[i] == "distance":
                value = draw(st.integers(1, 40)) / 8.0
            else:
                value = draw(st.sampled_from([(1, 0), (0, -2), (3, 4), (-1, 1), (0.5, -0.25)]))
        gain = draw(st.one_of(st.none(), st.integers(1, 9).map(float)))
        edges.append((i, j, value, gain))
    return sensing, pos, has_pos, edges


def _render(sensing, pos, has_pos, edges, agent_order, edge_order) -> str:
    out = ["hetform: 1", "name: prop", "agents:"]
    for i in agent_order:
        p = f", position: [{pos[i][0]:.2f}, {pos[i][1]:.2f}]" if has_pos[i] else ""
        out.append(f"  N{i}: {{sensing: {sensing[i]}{p}}}")
    out.append("edges:" if edges else "edges: []")
    for k in edge_order:
        i, j, value, gain = edges[k]
        item = f"from: N{i}, to: N{j}"
        if isinstance(value, float):
            item += f", distance: {value:.3f}"
        elif value is not None:
            item += f", bearing: [{float(value[0]):.2f}, {float(value[1]):.2f}]"
        if gain is not None:
            item += f", gain: {gain:.1f}"
        out.append(f"  - {{{item}}}")
    return "\n".join(out) + "\n"


def _by_key(result: LoadResult) -> dict:
    f = result.formation
    assert f is not None, result.findings
    ids = f.ids
    return {
        (ids[e.tail], ids[e.head]): (e.kind, e.distance, e.bearing, e.gain, e.derived)
        for e in f.edges
    }


@settings(max_examples=60, deadline=None)
@given(formations(), st.randoms(use_true_random=False))
def test_reordering_agents_and_edges_keeps_the_constraints(data, rnd):
    sensing, pos, has_pos, edges = data
    n, m = len(sensing), len(edges)
    base = load_spec_text(_render(sensing, pos, has_pos, edges, range(n), range(m)))
    agent_order, edge_order = list(range(n)), list(range(m))
    rnd.shuffle(agent_order)
    rnd.shuffle(edge_order)
    shuffled = load_spec_text(_render(sensing, pos, has_pos, edges, agent_order, edge_order))
    assert _by_key(base) == _by_key(shuffled)
    assert shuffled.formation.ids == tuple(f"N{i}" for i in agent_order)
    # and the constraints are the ones make_formation derives from the same data
    ref = make_formation(
        [(f"N{i}", sensing[i], pos[i] if has_pos[i] else None) for i in range(n)],
        [(f"N{i}", f"N{j}", v, g) for i, j, v, g in edges],
    )
    for e in ref.edges:
        kind, d, b, g, derived = _by_key(base)[(ref.agents[e.tail].id, ref.agents[e.head].id)]
        assert (kind, g, derived) == (e.kind, e.gain, e.derived)
        if kind == "distance":
            assert d == pytest.approx(e.distance, rel=1e-12)
        else:
            assert b == pytest.approx(e.bearing, abs=1e-12)
            assert math.hypot(*b) == pytest.approx(1.0, abs=1e-12)


_YAML_BITS = st.sampled_from(
    list("[]{}:,-#&*!|>'\"%@`?\t\n ") + ["---", "...", "\r\n", "yes", "1e3", "<<", "~", "\ufeff"]
)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.integers(0, len(EXAMPLE)), _YAML_BITS), max_size=6))
def test_mangled_specs_never_raise(edits):
    text = EXAMPLE
    for at, bit in edits:
        text = text[:at] + bit + text[at + 1 :]
    r = load_spec_text(text)
    assert r.ok == (r.formation is not None)
    for f in r.findings:
        assert f.severity == "error" and f.message
        assert f.line is None or (f.line >= 1 and f.column >= 1)


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=200))
def test_arbitrary_text_never_raises(text):
    r = load_spec_text(text)
    assert isinstance(r.findings, tuple)
    assert r.ok == (r.formation is not None)
