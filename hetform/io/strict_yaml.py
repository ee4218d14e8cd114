"""Strict YAML reading for spec files: events -> plain node tree, scalars resolved by hand.

Nothing here constructs Python objects from YAML.  The parser's event stream
(libyaml when available) is folded into a small tree of :class:`Scalar`,
:class:`Seq`, :class:`Map` and :class:`Void` nodes with an explicit stack, so

* deep nesting is cut off at :data:`MAX_DEPTH` instead of recursing,
* aliases are never expanded (an alias bomb costs one finding per alias),
* tags and anchors are reported and their nodes replaced by :class:`Void`,
* duplicate, null and non-string keys are reported when a mapping closes.

Scalars keep their text and whether they were plain (unquoted); the spec
checker decides what they mean with :func:`as_string` and :func:`as_number`,
which accept a plain scalar only when YAML 1.1 and YAML 1.2 would read it the
same way.

Complexity: linear in the length of the text.
"""

from __future__ import annotations

import functools
import math
import re
from typing import BinaryIO

import yaml
from yaml import events as ev

from hetform.core.model import Finding, Loc

try:  # libyaml is ~10x faster; the pure-Python parser gives the same events
    _Parser: type = yaml.CSafeLoader
except AttributeError:  # pragma: no cover - depends on how PyYAML was built
    _Parser = yaml.SafeLoader

#: Deepest nesting of mappings and sequences accepted; a spec needs 4.
MAX_DEPTH = 64
#: Largest spec accepted, in bytes (64 MiB; a 100,000-agent spec is about 25 MB).  Bigger
#: files are refused with a ``spec-too-large`` finding before they are read whole, so a
#: huge input cannot exhaust memory (loading costs about 8 bytes of memory per byte).
MAX_FILE_BYTES = 64 * 2**20

#: Characters YAML forbids in a stream (PyYAML's ``Reader.NON_PRINTABLE``).
_NON_PRINTABLE = re.compile(
    "[^\x09\x0a\x0d\x20-\x7e\x85\xa0-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]"
)


# --------------------------------------------------------------------- nodes
class Node:
    """A YAML node at 1-based ``line`` and ``column``."""

    __slots__ = ("line", "column")

    def __init__(self, line: int, column: int) -> None:
        self.line = line
        self.column = column

    @property
    def loc(self) -> Loc:
        return Loc(self.line, self.column)


class Scalar(Node):
    """A scalar's text; ``plain`` when unquoted (the only kind YAML resolves implicitly)."""

    __slots__ = ("value", "plain")

    def __init__(self, line: int, column: int, value: str, plain: bool) -> None:
        super().__init__(line, column)
        self.value = value
        self.plain = plain


class Seq(Node):
    __slots__ = ("items",)

    def __init__(self, line: int, column: int) -> None:
        super().__init__(line, column)
        self.items: list[Node] = []


class Map(Node):
    """``entries`` are ``(key, key node, value node)``.

    ``key`` is None when the key was rejected (already reported); of duplicate
    keys only the first keeps its key.
    """

    __slots__ = ("entries",)

    def __init__(self, line: int, column: int) -> None:
        super().__init__(line, column)
        self.entries: list[tuple[str | None, Node, Node]] = []


class Void(Node):
    """A node already reported (alias, tagged node): checkers skip it silently."""

    __slots__ = ()


def loc_of(mark: yaml.Mark) -> Loc:
    return Loc(mark.line + 1, mark.column + 1)


def _finding(rule: str, message: str, loc: Loc | None) -> Finding:
    if loc is None:
        return Finding(rule, "error", message)
    return Finding(rule, "error", message, loc.line, loc.column)


def _loc_at(text: str, index: int) -> Loc:
    """Line and column of ``text[index]``, counting line breaks as YAML does."""
    head = text[:index]
    lines = head.splitlines(keepends=True)
    if not lines:
        return Loc(1, 1)
    last = lines[-1]
    if last.endswith(("\n", "\r", "\x85", "\u2028", "\u2029")):
        return Loc(len(lines) + 1, 1)
    return Loc(len(lines), len(last) + 1)


# ------------------------------------------------------------------ decoding
def read_limited(stream: BinaryIO) -> bytes | None:
    """At most :data:`MAX_FILE_BYTES` of ``stream``; None when it holds more (nothing kept)."""
    data = stream.read(MAX_FILE_BYTES + 1)
    return None if len(data) > MAX_FILE_BYTES else data


def too_large() -> Finding:
    """The ``spec-too-large`` finding (the file is not read)."""
    return _finding(
        "spec-too-large",
        f"the file is larger than {MAX_FILE_BYTES // 2**20} MiB, the largest spec hetform reads "
        "(a 100,000-agent spec is about 25 MB); is it a spec? split it or remove the bulk",
        None,
    )


def decode(data: bytes) -> tuple[str | None, Finding | None]:
    """UTF-8 text of ``data`` (BOM skipped), or None and a ``spec-encoding`` finding."""
    fix = "save the file as UTF-8"
    if data.startswith((b"\xff\xfe\x00\x00", b"\x00\x00\xfe\xff")):
        return None, _finding("spec-encoding", f"the file is UTF-32 encoded; {fix}", Loc(1, 1))
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        return None, _finding("spec-encoding", f"the file is UTF-16 encoded; {fix}", Loc(1, 1))
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    nul = data.find(b"\x00")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        if 0 <= nul < exc.start:
            return None, _nul_finding(data, nul)
        where = _loc_at(data[: exc.start].decode("utf-8"), exc.start)
        byte = data[exc.start]
        return None, _finding(
            "spec-encoding", f"byte 0x{byte:02x} is not valid UTF-8; {fix}", where
        )
    if nul >= 0:
        return None, _nul_finding(data, nul)
    return text, None


def _nul_finding(data: bytes, index: int) -> Finding:
    prefix = data[:index].decode("utf-8", errors="replace")
    return _finding(
        "spec-encoding",
        "the file contains NUL bytes (is it UTF-16 without a byte-order mark, or not text?); "
        "save it as UTF-8 text",
        _loc_at(prefix, len(prefix)),
    )


def check_printable(text: str) -> Finding | None:
    """A ``spec-encoding`` finding at the first character YAML does not allow."""
    m = _NON_PRINTABLE.search(text)
    if m is None:
        return None
    ch = m.group()
    what = "a NUL character" if ch == "\x00" else f"the control character U+{ord(ch):04X}"
    if 0xD800 <= ord(ch) <= 0xDFFF:
        what = f"the lone surrogate U+{ord(ch):04X}"
    return _finding(
        "spec-encoding",
        f"the text contains {what}, which YAML does not allow; remove it (a spec is UTF-8 text)",
        _loc_at(text, m.start()),
    )


# ----------------------------------------------------------------- composing
def _tag_text(tag: str) -> str:
    return "!!" + tag[len("tag:yaml.org,2002:") :] if tag.startswith("tag:yaml.org,2002:") else tag


def compose(text: str, findings: list[Finding]) -> Node | None:
    """The first document of ``text`` as a node tree (None if empty or unreadable).

    Appends findings for syntax errors (``yaml-syntax``), nesting beyond
    :data:`MAX_DEPTH` (``yaml-depth``), several documents
    (``yaml-multi-document``), anchors and aliases (``yaml-alias``), tags
    (``yaml-tag``) and bad or duplicate mapping keys.  Never raises for any text.
    """
    parser = _Parser(text)
    mark = len(findings)
    try:
        return _compose(parser, findings)
    except yaml.MarkedYAMLError as exc:
        if "nesting depth" in str(exc.problem) and _Parser is not yaml.SafeLoader:
            # libyaml >= 0.2.5 stops at 1000 levels while scanning ahead, before the
            # events reach the MAX_DEPTH check: re-read with the pure-Python parser,
            # which reports the depth where hetform does, whatever libyaml says.
            del findings[mark:]
            dispose = getattr(parser, "dispose", None)
            if dispose is not None:
                dispose()
            parser = yaml.SafeLoader(text)
            try:
                return _compose(parser, findings)
            except yaml.MarkedYAMLError as exc2:
                findings.append(_syntax_finding(exc2, text))
            except yaml.YAMLError as exc2:
                findings.append(_finding("yaml-syntax", f"the YAML cannot be read: {exc2}", None))
            except (RecursionError, MemoryError):
                findings.append(
                    _finding(
                        "yaml-depth",
                        "the YAML is too deeply nested or too large to read",
                        Loc(1, 1),
                    )
                )
            return None
        findings.append(_syntax_finding(exc, text))
    except yaml.YAMLError as exc:  # ReaderError and friends carry no mark
        findings.append(_finding("yaml-syntax", f"the YAML cannot be read: {exc}", None))
    except (RecursionError, MemoryError):
        findings.append(
            _finding("yaml-depth", "the YAML is too deeply nested or too large to read", Loc(1, 1))
        )
    finally:
        dispose = getattr(parser, "dispose", None)
        if dispose is not None:
            dispose()
    return None


def _compose(parser: yaml.SafeLoader, findings: list[Finding]) -> Node | None:
    # Each open collection on the stack: [node, pending key node or None, void?].
    stack: list[list] = []
    root: Node | None = None
    documents = 0
    scalar_event, alias_event = ev.ScalarEvent, ev.AliasEvent
    map_start, seq_start = ev.MappingStartEvent, ev.SequenceStartEvent
    map_end, seq_end = ev.MappingEndEvent, ev.SequenceEndEvent

    def attach(node: Node) -> None:
        nonlocal root
        if not stack:
            root = node
            return
        top = stack[-1]
        parent = top[0]
        if type(parent) is Seq:
            parent.items.append(node)
        elif top[1] is None:
            top[1] = node
        else:
            parent.entries.append((None, top[1], node))
            top[1] = None

    def properties(event: ev.NodeEvent, mark: yaml.Mark) -> bool:
        """Report anchor and tag of ``event``; True when the node must become Void."""
        loc = loc_of(mark)
        if event.anchor is not None:
            findings.append(
                _finding(
                    "yaml-alias",
                    f"found the anchor `&{event.anchor}`; anchors and aliases are not "
                    "supported; write the value out",
                    loc,
                )
            )
        tag = event.tag
        if tag is not None:
            findings.append(
                _finding(
                    "yaml-tag",
                    f"found the tag `{_tag_text(tag)}`; tags are not allowed in a spec: "
                    "remove it and write the plain value",
                    loc,
                )
            )
            return True
        return False

    while True:
        event = parser.get_event()
        kind = type(event)
        if kind is scalar_event:
            mark = event.start_mark
            if (event.anchor is not None or event.tag is not None) and properties(event, mark):
                attach(Void(mark.line + 1, mark.column + 1))
            else:
                plain = not event.style and event.implicit[0]
                attach(Scalar(mark.line + 1, mark.column + 1, event.value, plain))
        elif kind is map_start or kind is seq_start:
            mark = event.start_mark
            if len(stack) >= MAX_DEPTH:
                findings.append(
                    _finding(
                        "yaml-depth",
                        f"the YAML nests deeper than {MAX_DEPTH} levels; a spec needs at most 4: "
                        "check the brackets and indentation",
                        loc_of(mark),
                    )
                )
                return None
            void = (event.anchor is not None or event.tag is not None) and properties(event, mark)
            node: Node = (Map if kind is map_start else Seq)(mark.line + 1, mark.column + 1)
            stack.append([node, None, void])
        elif kind is map_end or kind is seq_end:
            node, _, void = stack.pop()
            if type(node) is Map:
                _resolve_keys(node, findings)
            attach(Void(node.line, node.column) if void else node)
        elif kind is alias_event:
            loc = loc_of(event.start_mark)
            findings.append(
                _finding(
                    "yaml-alias",
                    f"found the alias `*{event.anchor}`; anchors and aliases are not supported; "
                    "write the value out",
                    loc,
                )
            )
            attach(Void(loc.line, loc.column))
        elif kind is ev.DocumentStartEvent:
            documents += 1
            if documents > 1:
                findings.append(
                    _finding(
                        "yaml-multi-document",
                        "a second YAML document starts here; a spec file holds one document: "
                        "remove the `---` line or split the file",
                        loc_of(event.start_mark),
                    )
                )
                return root
        elif kind is ev.StreamEndEvent:
            return root


_TAB_HINT = "; indent with spaces, not tabs"


def _syntax_finding(exc: yaml.MarkedYAMLError, text: str) -> Finding:
    mark = exc.problem_mark or exc.context_mark
    problem = (exc.problem or exc.context or "invalid YAML").strip()
    msg = f"YAML syntax error: {problem}"
    cm = exc.context_mark
    elsewhere = (
        cm is not None and mark is not None and (cm.line, cm.column) != (mark.line, mark.column)
    )
    if exc.context and elsewhere:
        msg += f" ({exc.context} that starts at line {cm.line + 1}, column {cm.column + 1})"
    hint = "fix the YAML syntax here"
    if mark is not None:
        lines = text.splitlines()
        line = lines[mark.line] if mark.line < len(lines) else ""
        if "\t" in line[: len(line) - len(line.lstrip(" \t"))] or "'\\t'" in problem:
            hint = "indent with spaces, not tabs"
    if "expected ',' or ']'" in problem:
        hint = "close the list with `]` (or add the missing comma)"
    elif "expected ',' or '}'" in problem:
        hint = "close the mapping with `}` (or add the missing comma)"
    elif "mapping values are not allowed" in problem:
        hint = 'quote a value that contains ": " (or fix the indentation)'
    elif "could not find expected ':'" in problem:
        hint = "write `key: value` (or fix the indentation)"
    msg += "; " + hint
    return _finding("yaml-syntax", msg, None if mark is None else loc_of(mark))


# ------------------------------------------------------------------ scalars
_Y11_BOOL = re.compile(r"(?i:y|n|yes|no|true|false|on|off)\Z")
_TRUE = frozenset({"y", "yes", "true", "on"})
_NULL = re.compile(r"(?i:~|null)?\Z")
_Y11_INT = re.compile(r"[-+]?(?:0b[01_]+|0[0-7_]+|0|[1-9][0-9_]*|0x[0-9a-fA-F_]+)\Z")
_Y11_FLOAT = re.compile(r"[-+]?(?:[0-9][0-9_]*)?\.[0-9._]*(?:[eE][-+][0-9]+)?\Z")
_SEXAGESIMAL = re.compile(r"[-+]?[0-9][0-9_]*(?::[0-5]?[0-9])+(?:\.[0-9_]*)?\Z")
_SPECIAL_FLOAT = re.compile(r"(?i:[-+]?\.inf|\.nan)\Z")
_TIMESTAMP = re.compile(
    r"[0-9]{4}-[0-9]{1,2}-[0-9]{1,2}"
    r"(?:(?:[Tt]|[ \t]+)[0-9]{1,2}:[0-9]{2}:[0-9]{2}(?:\.[0-9]*)?"
    r"(?:[ \t]*(?:Z|[-+][0-9]{1,2}(?::[0-9]{2})?))?)?\Z"
)
_Y12_INT = re.compile(r"[-+]?[0-9]+\Z|0o[0-7]+\Z|0x[0-9a-fA-F]+\Z")
_Y12_FLOAT = re.compile(r"[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?\Z")

#: Longest number text converted exactly (floats overflow beyond 309 digits anyway).
_MAX_DIGITS = 320

#: Numbers both YAML versions read with the same value.
_INT = re.compile(r"[-+]?(?:0|[1-9][0-9]*)\Z")
_FLOAT = re.compile(r"[-+]?(?:0|[1-9][0-9]*)\.[0-9]+(?:[eE][-+][0-9]+)?\Z")


def clip(text: str, limit: int = 40) -> str:
    """``text`` shortened for a message."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


#: Characters written as a two-character escape in a double-quoted scalar (YAML 1.2, 5.7).
_ESCAPES = {
    '"': '\\"',
    "\\": "\\\\",
    "\n": "\\n",
    "\r": "\\r",
    "\t": "\\t",
    "\b": "\\b",
    "\f": "\\f",
}


def quoted(value: str, ascii_only: bool = False) -> str:
    """``value`` as a double-quoted YAML scalar.

    Quotes, backslashes and control characters are escaped (``\\uXXXX`` for the other
    controls); with ``ascii_only`` every character above U+007F is too (``\\uXXXX``, or
    ``\\UXXXXXXXX`` above U+FFFF: a UTF-16 surrogate pair would read back as two lone
    surrogates, which the loader rejects).
    """
    out = ['"']
    for ch in value:
        c = ord(ch)
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif c < 0x20 or (ascii_only and c > 0x7F):
            out.append(f"\\u{c:04x}" if c <= 0xFFFF else f"\\U{c:08x}")
        else:
            out.append(ch)
    out.append('"')
    return "".join(out)


#: First characters of every plain scalar that some YAML version reads as a non-string.
_SUSPECT_START = frozenset("0123456789+-.~<=yYnNtTfFoO")


def implicit_reading(value: str) -> str | None:
    """How YAML 1.1 or 1.2 tools read the plain scalar ``value`` if not as a string.

    Returns a phrase such as ``"the boolean false by YAML 1.1 tools"``, or None
    when both versions read it as the string ``value``.
    """
    if value and value[0] not in _SUSPECT_START:
        return None
    return _implicit_reading(value)


@functools.lru_cache(maxsize=4096)
def _implicit_reading(value: str) -> str | None:
    if _NULL.match(value):
        return "null (no value) by YAML tools"
    if _Y11_BOOL.match(value):
        truth = "true" if value.lower() in _TRUE else "false"
        both = value in ("true", "True", "TRUE", "false", "False", "FALSE")
        return f"the boolean {truth} by YAML {'tools' if both else '1.1 tools'}"
    if _SPECIAL_FLOAT.match(value):
        return "a special floating-point number by YAML tools"
    y11 = bool(_Y11_INT.match(value) or _SEXAGESIMAL.match(value)) or (
        bool(_Y11_FLOAT.match(value)) and any(c.isdigit() for c in value)
    )
    y12 = bool(_Y12_INT.match(value) or _Y12_FLOAT.match(value))
    if y11 or y12:
        which = "YAML tools" if y11 and y12 else ("YAML 1.1 tools" if y11 else "YAML 1.2 tools")
        return f"a number by {which}"
    if _TIMESTAMP.match(value):
        return "a date by YAML 1.1 tools"
    if value == "<<":
        return "a merge key by YAML 1.1 tools"
    if value == "=":
        return "a value key by YAML 1.1 tools"
    return None


def describe(node: Node) -> str:
    """What ``node`` is, for "got ..." in messages."""
    if isinstance(node, Map):
        return "a mapping"
    if isinstance(node, Seq):
        return "a list"
    if isinstance(node, Scalar):
        if node.plain and node.value == "":
            return "nothing (an empty value)"
        if node.plain and implicit_reading(node.value) is not None:
            return f"`{clip(node.value)}`"
        return f"the string {quoted(clip(node.value))}"
    return "a value"


def as_string(node: Node, what: str) -> tuple[str | None, Finding | None]:
    """The string in ``node``, or None and a finding (None for a Void node).

    ``what`` names the value in messages, e.g. ``"the agent id"``.
    """
    if isinstance(node, Void):
        return None, None
    if not isinstance(node, Scalar):
        return None, _finding(
            "spec-type", f"{what} must be a string, got {describe(node)}", node.loc
        )
    if node.plain:
        if node.value == "":
            return None, _finding("spec-type", f"{what} is empty; write a string there", node.loc)
        ambiguous = _ambiguous(node, f"{what}: `{clip(node.value)}`")
        if ambiguous is not None:
            return None, ambiguous
    return node.value, None


def _ambiguous(node: Scalar, subject: str) -> Finding | None:
    """``yaml-ambiguous`` when the plain scalar ``node`` reads as something other than a
    string in YAML 1.1 or in other readers (``subject`` begins the message), else None."""
    reading = implicit_reading(node.value)
    if reading is None:
        return None
    return _finding(
        "yaml-ambiguous",
        f"{subject} is read as {reading}; quote it: {quoted(clip(node.value))}",
        node.loc,
    )


def _exponent_form(text: str) -> str:
    mantissa, _, exp = text.replace("E", "e").partition("e")
    if "." not in mantissa:
        mantissa += ".0"
    if exp[:1] not in ("+", "-"):
        exp = "+" + exp
    return f"{mantissa}e{exp}"


def _int_problem(text: str) -> str | None:
    """Why the plain scalar ``text`` is not accepted as a number, or None if it is one."""
    if len(text) > _MAX_DIGITS:
        return None  # too long to convert; the generic message applies
    sign = text[:1] if text[:1] in "+-" else ""
    body = text[len(sign) :]
    low = body.lower()
    if re.fullmatch(r"0x[0-9a-f_]+", low):
        digits = low[2:].replace("_", "")
        if digits:
            decimal = f"{sign}{int(digits, 16)}"
            return f"`{clip(text)}` is a hexadecimal number; write it in decimal: {decimal}"
    if re.fullmatch(r"0o[0-7]+", low):
        return (
            f"YAML 1.2 reads `{clip(text)}` as an octal number and YAML 1.1 as a string; "
            f"write it in decimal: {sign}{int(low[2:], 8)}"
        )
    if re.fullmatch(r"0b[01_]+", low) and low[2:].replace("_", ""):
        return (
            f"YAML 1.1 reads `{clip(text)}` as a binary number and YAML 1.2 as a string; "
            f"write it in decimal: {sign}{int(low[2:].replace('_', ''), 2)}"
        )
    if _SEXAGESIMAL.match(text):
        return (
            f"YAML 1.1 reads `{clip(text)}` as a sexagesimal (base 60) number and YAML 1.2 as a "
            "string; write the number in decimal"
        )
    if "_" in body and re.fullmatch(r"[0-9_.]+", body) and any(c.isdigit() for c in body):
        plain = body.replace("_", "")
        return (
            f"YAML 1.1 reads `{clip(text)}` as {sign}{plain} and YAML 1.2 as a string; "
            f"write {sign}{plain} without underscores"
        )
    if re.fullmatch(r"0[0-9]+", body):
        stripped = body.lstrip("0") or "0"
        if re.fullmatch(r"[0-7]+", body):
            return (
                f"YAML 1.1 reads `{clip(text)}` as the octal number {sign}{int(body, 8)} and "
                f"YAML 1.2 as {sign}{stripped}; write {sign}{stripped} without the leading zero"
            )
        return (
            f"YAML 1.1 reads `{clip(text)}` as a string and YAML 1.2 as {sign}{stripped}; "
            f"write {sign}{stripped} without the leading zero"
        )
    m = re.fullmatch(r"([0-9]*)\.([0-9]*)", body)
    if m and (m.group(1) or m.group(2)):
        whole = m.group(1).lstrip("0") or "0"
        frac = m.group(2) or "0"
        return (
            f"`{clip(text)}` is not in the portable number form; write {sign}{whole}.{frac} "
            "(digits on both sides of the dot, no leading zeros)"
        )
    m = re.fullmatch(r"([0-9]+(?:\.[0-9]*)?|\.[0-9]+)[eE]([-+]?[0-9]+)", body)
    if m:
        value = float(text)
        if not math.isfinite(value):
            return f"`{clip(text)}` is too large; write a finite number"
        fixed = _exponent_form(text)
        if not _FLOAT.match(fixed):
            fixed = repr(value)
        options = fixed if "e" in repr(value) or repr(value) == fixed else f"{value!r} or {fixed}"
        return f"YAML 1.1 reads `{clip(text)}` as a string; write {options}"
    return None


def as_number(
    node: Node, what: str, *, integer: bool = False
) -> tuple[float | int | None, Finding | None]:
    """The finite number in ``node``, or None and a finding (None for a Void node).

    Accepts only plain scalars that YAML 1.1 and 1.2 read as the same number:
    decimal integers without leading zeros or underscores and, unless
    ``integer``, floats with digits on both sides of the dot and a signed
    exponent (``1.0e+3``).  Integers are returned as ``int``, floats as ``float``.
    """
    if isinstance(node, Void):
        return None, None
    kind = "an integer" if integer else "a number"
    if not isinstance(node, Scalar):
        return None, _finding("spec-type", f"{what} must be {kind}, got {describe(node)}", node.loc)
    text = node.value
    if not node.plain:
        stripped = text.strip()
        if _INT.match(stripped) or (not integer and _FLOAT.match(stripped)):
            return None, _finding(
                "spec-type",
                f"{what} is the quoted string {quoted(clip(text))}; remove the quotes: {stripped}",
                node.loc,
            )
        return None, _finding(
            "spec-type", f"{what} must be {kind}, got the string {quoted(clip(text))}", node.loc
        )
    if _INT.match(text):
        if len(text) > _MAX_DIGITS:
            return None, _finding(
                "spec-value",
                f"{what}: `{clip(text)}` is too large; write a finite number",
                node.loc,
            )
        value: float | int = int(text)
        if not integer and not _finite(value):
            return None, _finding(
                "spec-value",
                f"{what}: `{clip(text)}` is too large; write a finite number",
                node.loc,
            )
        return value, None
    if _FLOAT.match(text):
        if integer:
            fix = text.split(".")[0] if float(text).is_integer() else "an integer"
            return None, _finding("spec-type", f"{what} must be {kind}; write {fix}", node.loc)
        value = float(text)
        if not math.isfinite(value):
            return None, _finding(
                "spec-value",
                f"{what}: `{clip(text)}` is too large; write a finite number",
                node.loc,
            )
        return value, None
    if text == "":
        return None, _finding("spec-type", f"{what} is empty; write {kind}", node.loc)
    if _SPECIAL_FLOAT.match(text):
        return None, _finding(
            "spec-value",
            f"{what}: `{clip(text)}` is not a finite number; write a finite number",
            node.loc,
        )
    problem = _int_problem(text)
    if problem is not None:
        return None, _finding("yaml-ambiguous", f"{what}: {problem}", node.loc)
    reading = implicit_reading(text)
    if reading is not None:
        return None, _finding(
            "spec-type", f"{what} must be {kind}; `{clip(text)}` is read as {reading}", node.loc
        )
    return None, _finding("spec-type", f"{what} must be {kind}, got `{clip(text)}`", node.loc)


def _finite(value: float) -> bool:
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False


def _resolve_keys(node: Map, findings: list[Finding]) -> None:
    """Give each entry of ``node`` its string key; report bad and duplicate keys."""
    first: dict[str, Loc] = {}
    resolved: list[tuple[str | None, Node, Node]] = []
    for _, knode, vnode in node.entries:
        key, problem = _key_string(knode)
        if problem is not None:
            findings.append(problem)
        if key is not None:
            if key in first:
                where = first[key]
                findings.append(
                    _finding(
                        "yaml-duplicate-key",
                        f"duplicate key {quoted(key)} (first at line {where.line}); YAML keeps "
                        "only one of them: remove or rename this one",
                        knode.loc,
                    )
                )
                key = None
            else:
                first[key] = knode.loc
        resolved.append((key, knode, vnode))
    node.entries = resolved


def _key_string(node: Node) -> tuple[str | None, Finding | None]:
    if isinstance(node, Scalar) and node.plain and _NULL.match(node.value):
        shown = "empty" if node.value == "" else f"`{clip(node.value)}`, which YAML reads as null"
        return None, _finding(
            "yaml-ambiguous",
            f"a key is {shown}; keys must be strings: write a name, quoted if needed",
            node.loc,
        )
    if isinstance(node, (Map, Seq)):
        return None, _finding(
            "spec-type",
            f"a key must be a string, got {describe(node)}; write a plain name",
            node.loc,
        )
    if isinstance(node, Scalar) and node.plain:
        ambiguous = _ambiguous(node, f"the key `{clip(node.value)}`")
        if ambiguous is not None:
            return None, ambiguous
    return as_string(node, "a key")
