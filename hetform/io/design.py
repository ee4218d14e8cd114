"""The `design:` section of a spec: `min_rate`, `gain_range`, `quoted_min_gains`."""

from __future__ import annotations

from hetform.io import strict_yaml as _yaml
from hetform.io.strict_yaml import Map, Node, Void, describe
from hetform.io.values import (
    Reader,
)

_DESIGN_KEYS = ("min_rate", "gain_range", "quoted_min_gains")


class DesignSection(Reader):
    """The `design:` section of a spec: `min_rate`, `gain_range`, `quoted_min_gains`."""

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
