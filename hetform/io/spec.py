"""Load and validate a formation spec (format version 1) into a :class:`~hetform.core.model.Formation`.

The loader never raises for any text: every problem becomes a
:class:`~hetform.core.model.Finding` with a stable rule id (:data:`SPEC_RULES`), the
1-based line and column of the offending YAML node, and a message that says
what is wrong and what to write instead.  As many findings as possible are
collected in one pass.  The format is documented in ``docs/spec.md``.

YAML is read strictly (see :mod:`hetform.io.strict_yaml`): no tags, anchors, aliases or
duplicate keys, and a plain scalar is accepted only when YAML 1.1 and YAML 1.2
read it the same way, so a spec means the same thing to every YAML tool.

Examples
--------
>>> r = load_spec_text('''
... hetform: 1
... name: pair
... agents:
...   A: {sensing: distance, position: [0.0, 0.0]}
...   B: {sensing: bearing, position: [2.0, 0.0]}
... edges:
...   - {from: A, to: B}
...   - {from: B, to: A, bearing: [-3, 0]}
... ''')
>>> r.ok, r.formation.edges[0].distance, r.formation.edges[1].bearing
(True, 2.0, (-1.0, 0.0))
>>> r = load_spec_text("hetform: 1\\nname: x\\nagents: {A: {sensing: no}}\\nedges: []\\n")
>>> r.ok, r.findings[0].rule, r.findings[0].line, r.findings[0].column
(False, 'yaml-ambiguous', 3, 23)
"""

from __future__ import annotations

import difflib
import math
import os
import re
from dataclasses import dataclass

from hetform.core.model import (
    BEARING,
    DISTANCE,
    Agent,
    Edge,
    Finding,
    Formation,
    Loc,
    Sensing,
    unit,
)
from hetform.core.rules import SPEC_RULES
from hetform.io import strict_yaml as _yaml
from hetform.io.strict_yaml import Map, Node, Scalar, Seq, Void, as_number, as_string, describe

__all__ = ["FORMAT_VERSION", "SPEC_RULES", "LoadResult", "load_spec", "load_spec_text"]

#: The spec format version this module reads.
FORMAT_VERSION = 1


_NAME = re.compile(r"[A-Za-z0-9_.-]+")
#: Largest magnitude of a position coordinate, distance, bearing component, gain or rate.
MAX_MAGNITUDE = 1e12
_TOP_KEYS = ("hetform", "name", "description", "dimension", "agents", "edges", "merge", "design")
_AGENT_KEYS = ("sensing", "position")
_EDGE_KEYS = ("from", "to", "distance", "bearing", "gain")
_DESIGN_KEYS = ("min_rate", "gain_range", "quoted_min_gains")
_SENSING = (DISTANCE, BEARING)
_LIST_LIMIT = 10  # agents named at most in one message


@dataclass(frozen=True)
class LoadResult:
    """Outcome of loading a spec.

    Attributes
    ----------
    path : str
        The file read (``"<string>"`` for text).
    formation : Formation or None
        The validated formation; None when any finding is an error.
    findings : tuple of Finding
        Every problem found, sorted by (line, column).
    """

    path: str
    formation: Formation | None
    findings: tuple[Finding, ...]

    @property
    def ok(self) -> bool:
        """True when no finding has severity ``"error"``."""
        return not any(f.severity == "error" for f in self.findings)


def load_spec(path: str | os.PathLike[str]) -> LoadResult:
    """Read and validate the spec file at ``path``.

    The bytes must be UTF-8 (a UTF-8 byte-order mark is skipped); UTF-16,
    UTF-32, invalid UTF-8 and NUL bytes give a ``spec-encoding`` finding; a file
    larger than ``MAX_FILE_BYTES`` (64 MiB) a ``spec-too-large`` finding.

    Raises
    ------
    OSError
        When the file cannot be read (missing, a directory, no permission).
    """
    name = os.fspath(path)
    with open(name, "rb") as fh:
        data = _yaml.read_limited(fh)
    if data is None:
        return LoadResult(str(name), None, (_yaml.too_large(),))
    text, problem = _yaml.decode(data)
    if text is None:
        return LoadResult(str(name), None, (problem,) if problem is not None else ())
    return load_spec_text(text, str(name))


def load_spec_text(text: str, path: str = "<string>") -> LoadResult:
    """Validate the spec in ``text``; ``path`` is only recorded.  Never raises.

    Complexity: linear in ``len(text)``.
    """
    if text.startswith("\ufeff"):
        text = text[1:]
    problem = _yaml.check_printable(text)
    if problem is not None:
        return LoadResult(path, None, (problem,))
    findings: list[Finding] = []
    root = _yaml.compose(text, findings)
    formation = None
    if root is None:
        if not findings:
            findings.append(_error("spec-empty", _EMPTY, Loc(1, 1)))
    else:
        formation = _Checker(findings).spec(root, path)
    findings.sort(key=lambda f: (f.line or 0, f.column or 0))
    if any(f.severity == "error" for f in findings):
        formation = None
    return LoadResult(path, formation, tuple(findings))


_EMPTY = "the file is empty; a spec starts with `hetform: 1`"


def _error(rule: str, message: str, loc: Loc | None) -> Finding:
    if loc is None:
        return Finding(rule, "error", message)
    return Finding(rule, "error", message, loc.line, loc.column)


def _closest(word: str, choices: list[str] | tuple[str, ...]) -> str | None:
    best = difflib.get_close_matches(word, choices, n=1, cutoff=0.6)
    return best[0] if best else None


def _names(ids: list[str]) -> str:
    shown = ", ".join(ids[:_LIST_LIMIT])
    return shown + (f" and {len(ids) - _LIST_LIMIT} more" if len(ids) > _LIST_LIMIT else "")


@dataclass
class _AgentEntry:
    index: int
    id: str
    sensing: str | None  # None when invalid (already reported)
    position: tuple[float, float] | None
    loc: Loc
    bad_position: bool = False  # a position was given but rejected (already reported)


class _Checker:
    """One pass over the node tree, appending findings and collecting the formation's parts."""

    def __init__(self, findings: list[Finding]) -> None:
        self.findings = findings
        self.agents: dict[str, _AgentEntry] = {}
        self.rejected_ids: set[str] = set()  # agent keys already reported as bad

    def error(self, rule: str, message: str, loc: Loc | None) -> None:
        self.findings.append(_error(rule, message, loc))

    def report(self, problem: Finding | None) -> None:
        if problem is not None:
            self.findings.append(problem)

    def string(self, node: Node, what: str) -> str | None:
        value, problem = as_string(node, what)
        self.report(problem)
        return value

    def number(self, node: Node, what: str, *, integer: bool = False) -> float | int | None:
        value, problem = as_number(node, what, integer=integer)
        self.report(problem)
        return value

    def positive(self, node: Node, what: str) -> float | None:
        value = self.number(node, what)
        if value is None:
            return None
        if value <= 0:
            self.error(
                "spec-value", f"{what} must be > 0, got {value}; write a positive number", node.loc
            )
            return None
        if not self.in_range(value, node, what):
            return None
        return float(value)

    def in_range(self, value: float, node: Node, what: str) -> bool:
        """Magnitudes above :data:`MAX_MAGNITUDE` are refused (squares of lengths must not overflow)."""
        if abs(value) > MAX_MAGNITUDE:
            self.error(
                "spec-value",
                f"{what} is {value:g}, larger than {MAX_MAGNITUDE:g}: hetform computes with "
                "squared lengths in double precision; rescale the units (e.g. km instead of m)",
                node.loc,
            )
            return False
        return True

    def vector(
        self, node: Node, what: str, form: str = "[x, y]", why: str = " (the dimension is 2)"
    ) -> tuple[float, float] | None:
        """A pair of finite numbers written ``form``."""
        if isinstance(node, Void):
            return None
        if not isinstance(node, Seq):
            self.error("spec-type", f"{what} must be a list {form}, got {describe(node)}", node.loc)
            return None
        if len(node.items) != 2:
            self.error(
                "spec-value",
                f"{what} must have 2 numbers {form}{why}, got {len(node.items)}",
                node.loc,
            )
            return None
        names = form.strip("[]").split(", ")
        xy = [
            self.number(item, f"{axis} in {what}")
            for item, axis in zip(node.items, names, strict=True)
        ]
        if xy[0] is None or xy[1] is None:
            return None
        if not all(
            self.in_range(float(x), item, f"{axis} in {what}")  # type: ignore[arg-type]
            for x, item, axis in zip(xy, node.items, names, strict=True)
        ):
            return None
        return (float(xy[0]), float(xy[1]))

    def mapping(
        self, node: Node, where: str, known: tuple[str, ...], example: str
    ) -> dict[str, tuple[Node, Node]] | None:
        """The known entries of the mapping ``node``; reports a non-mapping and unknown keys."""
        if isinstance(node, Void):
            return None
        if not isinstance(node, Map):
            self.error(
                "spec-type",
                f"{where} must be a mapping such as `{example}`, got {describe(node)}",
                node.loc,
            )
            return None
        out: dict[str, tuple[Node, Node]] = {}
        for key, knode, vnode in node.entries:
            if key is None:
                continue
            if key in known:
                out[key] = (knode, vnode)
                continue
            best = _closest(key, known)
            keys = ", ".join(known)
            hint = (
                f"did you mean `{best}`? (the keys are: {keys})"
                if best
                else f"the keys are: {keys}"
            )
            self.error(
                "spec-unknown-key",
                f"unknown key {_yaml.quoted(key)} in {where}; {hint}",
                knode.loc,
            )
        return out

    # ------------------------------------------------------------ top level
    def spec(self, root: Node, path: str) -> Formation | None:
        if isinstance(root, Scalar) and root.plain and root.value == "":
            self.error("spec-empty", _EMPTY, Loc(1, 1))
            return None
        if isinstance(root, Void):
            return None
        if not isinstance(root, Map):
            self.error(
                "spec-type",
                "a spec is a mapping of keys (`hetform: 1`, `name: ...`, `agents: ...`, "
                f"`edges: ...`), but this file holds {describe(root)}",
                root.loc,
            )
            return None
        # The version first: the keys of another format version are not ours to judge.
        if not self.version(root, {k: (kn, vn) for k, kn, vn in root.entries if k == "hetform"}):
            return None
        top = self.mapping(root, "the top level", _TOP_KEYS, "hetform: 1")
        assert top is not None

        name = None
        if "name" not in top:
            self.error(
                "spec-missing-key",
                "the spec has no `name`; add e.g. `name: my-formation`",
                root.loc,
            )
        else:
            name = self.name(top["name"][1])
        description = ""
        if "description" in top:
            description = self.string(top["description"][1], "the description") or ""
        self.dimension(top)

        agents = self.agents_section(root, top)
        edges = self.edges_section(root, top)
        merge, merge_loc = self.merge_section(top)
        design = self.design_section(top)

        if any(f.severity == "error" for f in self.findings) or name is None:
            return None
        return Formation(
            name=name,
            agents=agents,
            edges=edges,
            description=description,
            dimension=2,
            merge=merge,
            path=path,
            merge_loc=merge_loc,
            design=design,
        )

    def version(self, root: Map, top: dict[str, tuple[Node, Node]]) -> bool:
        """Check ``hetform:``; False when it names another format (then nothing else is checked)."""
        if "hetform" not in top:
            self.error(
                "spec-missing-key",
                f"the format version is missing; add `hetform: {FORMAT_VERSION}` as the first line",
                root.loc,
            )
            return True
        node = top["hetform"][1]
        version = self.number(node, "the format version `hetform`", integer=True)
        if version is not None and version != FORMAT_VERSION:
            self.error(
                "spec-version",
                f"format version {version} is not supported; this hetform reads version "
                f"{FORMAT_VERSION} (write `hetform: {FORMAT_VERSION}`)",
                node.loc,
            )
            return False
        return True

    def name(self, node: Node) -> str | None:
        name = self.string(node, "the name")
        if name is None:
            return None
        if not _NAME.fullmatch(name):
            fixed = re.sub(r"[^A-Za-z0-9_.-]+", "-", name).strip("-") or "my-formation"
            self.error(
                "spec-value",
                f"the name {_yaml.quoted(_yaml.clip(name))} may only contain letters, digits, "
                f"`_`, `.` and `-`; write e.g. `name: {_yaml.clip(fixed)}`",
                node.loc,
            )
            return None
        return name

    def dimension(self, top: dict[str, tuple[Node, Node]]) -> None:
        if "dimension" not in top:
            return
        node = top["dimension"][1]
        dim = self.number(node, "the dimension", integer=True)
        if dim is None or dim == 2:
            return
        yet = " yet" if dim == 3 else ""
        self.error(
            "spec-dimension",
            f"dimension {dim} is not supported{yet}; only 2 (write `dimension: 2` or remove "
            "the key)",
            node.loc,
        )

    # --------------------------------------------------------------- agents
    def agents_section(self, root: Map, top: dict[str, tuple[Node, Node]]) -> tuple[Agent, ...]:
        example = "R1: {sensing: distance}"
        if "agents" not in top:
            self.error(
                "spec-missing-key",
                "the spec has no `agents`; add a mapping of agent id to agent, e.g. "
                f"`agents: {{{example}}}`",
                root.loc,
            )
            return ()
        node = top["agents"][1]
        if isinstance(node, Void):
            return ()
        if not isinstance(node, Map):
            self.error(
                "spec-type",
                f"`agents` must be a mapping of agent id to agent, e.g. `{example}`, "
                f"got {describe(node)}",
                node.loc,
            )
            return ()
        if not node.entries:
            self.error(
                "spec-value",
                f"`agents` is empty; list at least one agent, e.g. `{example}`",
                node.loc,
            )
            return ()
        out: list[Agent] = []
        for key, knode, vnode in node.entries:
            if key is None:
                if isinstance(knode, Scalar):
                    self.rejected_ids.add(knode.value)
                continue
            agent = self.agent(key, knode, vnode)
            if agent is not None:
                out.append(agent)
        return tuple(out)

    def agent(self, key: str, knode: Node, vnode: Node) -> Agent | None:
        if key == "" or "->" in key or key != key.strip():
            fixed = re.sub(r"\s+", "_", key.replace("->", "_").strip()) or "A"
            self.error(
                "spec-value",
                f"the agent id {_yaml.quoted(key)} must be non-empty, without `->` and without "
                f"spaces at its ends; write e.g. `{fixed}`",
                knode.loc,
            )
            self.rejected_ids.add(key)
            return None
        fields = self.mapping(vnode, f"agent {key}", _AGENT_KEYS, "{sensing: distance}")
        entry = _AgentEntry(len(self.agents), key, None, None, knode.loc)
        self.agents[key] = entry
        if fields is None:
            return None
        if "sensing" not in fields:
            self.error(
                "spec-missing-key",
                f"agent {key} has no `sensing`; add `sensing: distance` or `sensing: bearing`",
                vnode.loc,
            )
        else:
            snode = fields["sensing"][1]
            sensing = self.string(snode, f"the sensing of agent {key}")
            if sensing is not None and sensing not in _SENSING:
                best = _closest(sensing, _SENSING)
                hint = f"; did you mean `{best}`?" if best else ""
                self.error(
                    "spec-value",
                    f"the sensing of agent {key} must be `distance` or `bearing`, got "
                    f"{_yaml.quoted(sensing)}{hint}",
                    snode.loc,
                )
            elif sensing is not None:
                entry.sensing = sensing
        if "position" in fields:
            entry.position = self.vector(fields["position"][1], f"the position of agent {key}")
            entry.bad_position = entry.position is None
        if entry.sensing is None:
            return None
        return Agent(key, entry.sensing, entry.position, knode.loc)  # type: ignore[arg-type]

    def agent_ref(self, node: Node, what: str, context: str, key: str = "") -> _AgentEntry | None:
        """The agent named by ``node`` (a string); reports unknown ids."""
        ident = self.string(node, what)
        if ident is None:
            return None
        entry = self.agents.get(ident)
        if entry is None and ident not in self.rejected_ids:
            known = list(self.agents)
            best = _closest(ident, known)
            hint = (
                f"did you mean `{best}`?"
                if best
                else (f"the agents are {_names(known)}" if known else "`agents:` lists none")
            )
            self.error(
                "spec-unknown-agent",
                f"{context}: `{key}{ident}` names no agent; {hint} "
                "(every agent must be declared under `agents:`)",
                node.loc,
            )
        return entry

    # ---------------------------------------------------------------- edges
    def edges_section(self, root: Map, top: dict[str, tuple[Node, Node]]) -> tuple[Edge, ...]:
        example = "{from: A, to: B, distance: 1.0}"
        if "edges" not in top:
            self.error(
                "spec-missing-key",
                f"the spec has no `edges`; add a list of edges, e.g. `edges: [{example}]` "
                "(or `edges: []`)",
                root.loc,
            )
            return ()
        node = top["edges"][1]
        if isinstance(node, Void):
            return ()
        if not isinstance(node, Seq):
            self.error(
                "spec-type",
                f"`edges` must be a list of edges, e.g. `- {example}`, got {describe(node)}",
                node.loc,
            )
            return ()
        seen: dict[tuple[str, str], Loc] = {}
        out: list[Edge] = []
        for number, item in enumerate(node.items, start=1):
            edge = self.edge(number, item, seen, example)
            if edge is not None:
                out.append(edge)
        return tuple(out)

    def edge(
        self, number: int, item: Node, seen: dict[tuple[str, str], Loc], example: str
    ) -> Edge | None:
        fields = self.mapping(item, f"edge {number}", _EDGE_KEYS, example)
        if fields is None:
            return None
        ends: dict[str, _AgentEntry | None] = {}
        ids: dict[str, str | None] = {}
        for end, role in (
            ("from", "the agent that measures and controls"),
            ("to", "the measured agent"),
        ):
            if end not in fields:
                self.error(
                    "spec-missing-key",
                    f"edge {number} has no `{end}`; add `{end}: <agent id>` ({role})",
                    item.loc,
                )
                ends[end], ids[end] = None, None
                continue
            vnode = fields[end][1]
            found = self.agent_ref(vnode, f"`{end}` of edge {number}", f"edge {number}", f"{end}: ")
            ends[end], ids[end] = found, (found.id if found is not None else None)
        tail, head = ends["from"], ends["to"]
        label = (
            f"{ids['from']}->{ids['to']}" if tail is not None and head is not None else str(number)
        )

        ok = tail is not None and head is not None
        if tail is not None and head is not None:
            if tail.id == head.id:
                self.error(
                    "spec-self-loop",
                    f"edge {label} is a self-loop; an agent cannot measure itself: change `to` "
                    "to another agent",
                    item.loc,
                )
                ok = False
            elif (tail.id, head.id) in seen:
                first = seen[(tail.id, head.id)]
                self.error(
                    "spec-duplicate-edge",
                    f"edge {label} is given twice (first at line {first.line}, column "
                    f"{first.column}); remove one of them",
                    item.loc,
                )
                ok = False
            else:
                seen[(tail.id, head.id)] = item.loc

        gain = None
        if "gain" in fields:
            gain = self.positive(fields["gain"][1], f"the gain of edge {label}")
        sensing = tail.sensing if tail is not None else None
        distance = bearing = None
        derived = False
        for key in ("distance", "bearing"):
            if key not in fields:
                continue
            knode, vnode = fields[key]
            if sensing is not None and key != sensing:
                need = "distance: <number>" if sensing == DISTANCE else "bearing: [x, y]"
                self.error(
                    "spec-constraint-kind",
                    f"{ids['from']} senses {sensing}, so edge {label} needs `{need}`, not `{key}`",
                    knode.loc,
                )
                ok = False
            elif key == DISTANCE:
                distance = self.positive(vnode, f"the distance of edge {label}")
            else:
                bearing = self.direction(vnode, f"the bearing of edge {label}", label)
        if sensing is None or not ok:
            return None
        assert tail is not None and head is not None
        if sensing not in fields:
            value = self.derive(tail, head, label, sensing, item.loc)
            if value is None:
                return None
            derived = True
            if sensing == DISTANCE:
                distance = value  # type: ignore[assignment]
            else:
                bearing = value  # type: ignore[assignment]
        if sensing == DISTANCE and distance is None or sensing == BEARING and bearing is None:
            return None
        kind: Sensing = DISTANCE if sensing == DISTANCE else BEARING
        return Edge(
            tail.index,
            head.index,
            kind,
            distance=distance,
            bearing=bearing,
            gain=gain,
            derived=derived,
            loc=item.loc,
        )

    def direction(self, node: Node, what: str, label: str) -> tuple[float, float] | None:
        v = self.vector(node, what)
        if v is None:
            return None
        d = _direction(v)
        if d is None:
            frm, _, to = label.partition("->")
            towards = f" pointing from {frm} towards {to}" if to else ""
            self.error(
                "spec-value",
                f"{what} is [0, 0], which has no direction; write a nonzero [x, y]{towards}",
                node.loc,
            )
        return d

    def derive(
        self, tail: _AgentEntry, head: _AgentEntry, label: str, sensing: str, loc: Loc
    ) -> float | tuple[float, float] | None:
        """The constraint of an edge that gives none, from the two sketch positions."""
        need = "distance: <number>" if sensing == DISTANCE else "bearing: [x, y]"
        if tail.bad_position or head.bad_position:
            return None  # the position's own finding says what is wrong
        missing = [a.id for a in (tail, head) if a.position is None]
        if missing:
            which = " and ".join(missing)
            self.error(
                "spec-constraint-kind",
                f"edge {label} gives no {sensing}; {tail.id} senses {sensing}, so write `{need}` "
                f"(or give {which} a `position` to derive it)",
                loc,
            )
            return None
        pt, ph = tail.position, head.position
        assert pt is not None and ph is not None
        z = (ph[0] - pt[0], ph[1] - pt[1])
        value: float | tuple[float, float] | None
        value = math.hypot(*z) if sensing == DISTANCE else _direction(z)
        if value is None or value == 0.0 or value == math.inf:
            self.error(
                "spec-value",
                f"agents {tail.id} and {head.id} have the same position, so edge {label} has no "
                f"{sensing} to derive; write `{need}` or move one of them",
                loc,
            )
            return None
        return value

    # ---------------------------------------------------------------- merge
    def merge_section(
        self, top: dict[str, tuple[Node, Node]]
    ) -> tuple[tuple[tuple[int, ...], ...] | None, tuple[Loc | None, ...] | None]:
        if "merge" not in top:
            return None, None
        node = top["merge"][1]
        example = "[[R1, R2], [R3]]"
        if isinstance(node, Void):
            return None, None
        if not isinstance(node, Seq):
            self.error(
                "spec-type",
                f"`merge` must be a list of lists of agent ids, e.g. `{example}`, "
                f"got {describe(node)}",
                node.loc,
            )
            return None, None
        if not node.items:
            self.error(
                "spec-merge",
                f"`merge` is empty; remove it or list the construction order, e.g. `{example}`",
                node.loc,
            )
            return None, None
        listed: dict[str, Loc] = {}
        steps: list[tuple[int, ...]] = []
        complete = True
        for number, item in enumerate(node.items, start=1):
            if isinstance(item, Void):
                complete = False
                continue
            if not isinstance(item, Seq):
                shown = f"[{item.value}]" if isinstance(item, Scalar) and item.value else "[R3]"
                self.error(
                    "spec-type",
                    f"merge item {number} must be a list of agent ids, e.g. `{shown}`, "
                    f"got {describe(item)}",
                    item.loc,
                )
                complete = False
                continue
            if not item.items:
                self.error(
                    "spec-merge",
                    f"merge item {number} is empty; list the agents that join at this step "
                    "(or remove the item)",
                    item.loc,
                )
                continue
            if number == 1 and len(item.items) < 2:
                self.error(
                    "spec-merge",
                    "the first merge item is the core and needs at least 2 agents, e.g. `[R1, R2]`",
                    item.loc,
                )
            step: list[int] = []
            for member in item.items:
                entry = self.agent_ref(member, "an agent id in `merge`", f"merge item {number}")
                if entry is None:
                    complete = False
                    continue
                if entry.id in listed:
                    self.error(
                        "spec-merge",
                        f"agent {entry.id} is listed twice in `merge` (first at line "
                        f"{listed[entry.id].line}, column {listed[entry.id].column}); each agent "
                        "joins exactly once: remove this one",
                        member.loc,
                    )
                    continue
                listed[entry.id] = member.loc
                step.append(entry.index)
            steps.append(tuple(step))
        missing = [a for a in self.agents if a not in listed]
        if missing and complete:
            self.error(
                "spec-merge",
                f"`merge` does not list {_names(missing)}; every agent must appear exactly once: "
                f"add {'it' if len(missing) == 1 else 'them'} to an item",
                node.loc,
            )
        locs = tuple(item.loc for item in node.items)
        return tuple(steps), locs

    # --------------------------------------------------------------- design
    def design_section(self, top: dict[str, tuple[Node, Node]]) -> dict[str, object]:
        if "design" not in top:
            return {}
        fields = self.mapping(
            top["design"][1], "`design`", _DESIGN_KEYS, "{min_rate: 0.5, gain_range: [0.1, 100.0]}"
        )
        if fields is None:
            return {}
        design: dict[str, object] = {}
        if "min_rate" in fields:
            rate = self.positive(fields["min_rate"][1], "design.min_rate")
            if rate is not None:
                design["min_rate"] = rate
        if "gain_range" in fields:
            node = fields["gain_range"][1]
            pair = self.vector(node, "design.gain_range", "[lo, hi]", "")
            if pair is not None:
                lo, hi = pair
                if 0 < lo < hi:
                    design["gain_range"] = (lo, hi)
                else:
                    self.error(
                        "spec-value",
                        f"design.gain_range must be [lo, hi] with 0 < lo < hi, got [{lo}, {hi}]; "
                        "write e.g. `[0.1, 100.0]`",
                        node.loc,
                    )
        if "quoted_min_gains" in fields:
            node = fields["quoted_min_gains"][1]
            if isinstance(node, Void):
                pass  # a tag or alias, already reported
            elif not isinstance(node, Map):
                self.error(
                    "spec-type",
                    "design.quoted_min_gains must be a mapping of edge names to numbers, such "
                    f"as `{{R1->R3: 0.9037}}`, got {describe(node)}",
                    node.loc,
                )
            else:
                quoted: dict[str, float] = {}
                for key, knode, vnode in node.entries:
                    if key is None:
                        continue
                    if "->" not in key:
                        self.error(
                            "spec-value",
                            f"design.quoted_min_gains keys name edges as FROM->TO, got "
                            f"{_yaml.quoted(key)}",
                            knode.loc,
                        )
                        continue
                    value = self.positive(vnode, f"design.quoted_min_gains.{key}")
                    if value is not None:
                        quoted[key] = value
                design["quoted_min_gains"] = quoted
        return design


def _direction(v: tuple[float, float]) -> tuple[float, float] | None:
    """Unit vector along ``v`` (None for the zero vector); safe for huge and tiny components."""
    scale = max(abs(v[0]), abs(v[1]))
    if scale == 0.0 or not math.isfinite(scale):
        return None
    return unit((v[0] / scale, v[1] / scale))
