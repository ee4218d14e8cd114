"""The `merge:` section of a spec: the merge order as agent indices."""

from __future__ import annotations

from hetform.core.model import (
    Loc,
)
from hetform.io.agents import AgentsSection
from hetform.io.strict_yaml import Node, Scalar, Seq, Void, describe
from hetform.io.values import (
    name_list,
)


class MergeSection(AgentsSection):
    """The `merge:` section of a spec: the merge order as agent indices."""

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
                f"`merge` does not list {name_list(missing)}; every agent must appear exactly once: "
                f"add {'it' if len(missing) == 1 else 'them'} to an item",
                node.loc,
            )
        locs = tuple(item.loc for item in node.items)
        return tuple(steps), locs
