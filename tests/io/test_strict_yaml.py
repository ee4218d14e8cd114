"""Tests of hetform.io.strict_yaml: encoding, YAML strictness, aliases, depth, the parser.

Ambiguous plain scalars and non-portable numbers are findings, located; the pure-Python
parser gives the C parser's findings.
"""

from __future__ import annotations

import time

import pytest
import yaml

from hetform.core.model import Loc
from hetform.io import strict_yaml as _yaml
from hetform.io.spec import load_spec, load_spec_text
from tests.io.helpers import AGENTS_AB, EXAMPLE, HEAD, RULE_CASES, load, only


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


def test_crlf_line_numbers_are_right():
    text = EXAMPLE.replace("\n", "\r\n").replace("R3: {sensing: bearing}", "R3: {sensing: on}")
    r = load_spec_text(text)
    f = only(r, "yaml-ambiguous")
    assert (f.line, f.column) == (8, 17)
    assert "`on` is read as the boolean true by YAML 1.1 tools" in f.message
    ok = load_spec_text(EXAMPLE.replace("\n", "\r\n"))
    assert ok.ok and [e.loc.line for e in ok.formation.edges] == [10, 11, 12, 13]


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


def test_integer_keys_are_rejected():
    f = only(load("agents:\n  1: {sensing: distance}\nedges: []\n"), "yaml-ambiguous")
    assert (f.line, f.column) == (4, 3)
    assert f.message == 'the key `1` is read as a number by YAML tools; quote it: "1"'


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
