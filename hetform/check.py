"""``hetform check``: every structural verdict on one spec, with its evidence.

:func:`check_formation` runs the pipeline spec -> shape -> structure on a
loaded formation; :func:`check_path` adds loading.  Both return a
:class:`FileReport`, whose :meth:`FileReport.to_dict` is the JSON document of
one file (schema in docs/spec.md, "Output").
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from hetform.model import Finding, Formation
from hetform.pebble import GenericRigidity, generic_rigidity
from hetform.rigidity import InfinitesimalRigidity, infinitesimal_rigidity
from hetform.shape import LSQ_STARTS, ShapeResult, realize
from hetform.spec import load_spec, load_spec_text
from hetform.structure import MergeResult, Persistence, merge_order, persistence

#: Relative singular-value tolerance of the rank test at the target shape.
RANK_TOL = 1e-9

STATUS_CERTIFIED = "certified"
STATUS_FAILED = "failed"
STATUS_ERROR = "error"


@dataclass(frozen=True)
class FileReport:
    """Everything ``hetform check`` says about one file.

    ``status`` is ``certified`` (no error finding), ``failed`` (the spec was
    analysed and some verdict fails) or ``error`` (the spec could not be read
    or validated, so nothing was analysed).
    """

    path: str
    status: str
    findings: tuple[Finding, ...]
    formation: Formation | None = None
    shape: ShapeResult | None = None
    generic: GenericRigidity | None = None
    infinitesimal: InfinitesimalRigidity | None = None
    persistence: Persistence | None = None
    merge: MergeResult | None = None
    extra: dict[str, object] = field(default_factory=dict)

    @property
    def name(self) -> str | None:
        return self.formation.name if self.formation is not None else None

    def to_dict(self) -> dict[str, object]:
        """The JSON-ready document of this file (plain Python scalars only)."""
        return file_report_dict(self)


def _sorted_findings(findings: list[Finding]) -> tuple[Finding, ...]:
    order = {"error": 0, "warning": 1, "info": 2}
    return tuple(
        sorted(
            findings, key=lambda f: (f.line or 0, f.column or 0, order.get(f.severity, 3), f.rule)
        )
    )


def check_formation(formation: Formation, *, rank_tol: float = RANK_TOL,
                    path: str | None = None) -> FileReport:
    """Run every structural verdict on a loaded formation.

    Parameters
    ----------
    formation : Formation
    rank_tol : float
        Relative tolerance of the rank test at the target shape.
    path : str, optional
        Overrides ``formation.path`` in the report.

    Returns
    -------
    FileReport
        ``status`` is ``failed`` when any finding has severity ``error``.
    """
    findings: list[Finding] = []
    gen = generic_rigidity(formation)
    # A formation that is not rigid has a continuum of realizations: one least-squares
    # start (from the sketch) gives the one the designer drew; more would say nothing.
    shape = realize(formation, lsq_starts=LSQ_STARTS if gen.rigid else 1)
    findings.extend(f for f in shape.findings if gen.rigid or f.rule != "shape-method")
    inf = None
    if shape.positions is not None:
        inf = infinitesimal_rigidity(formation, shape.positions, rank_tol=rank_tol)
    findings.extend(_rigidity_findings(formation, gen, inf))
    per = persistence(formation)
    findings.extend(_persistence_findings(formation, gen, per))
    mer = merge_order(formation)
    findings.extend(mer.findings)
    status = STATUS_FAILED if any(f.severity == "error" for f in findings) else STATUS_CERTIFIED
    return FileReport(
        path=path or formation.path,
        status=status,
        findings=_sorted_findings(findings),
        formation=formation,
        shape=shape,
        generic=gen,
        infinitesimal=inf,
        persistence=per,
        merge=mer,
    )


def check_path(path: str | os.PathLike[str], *, rank_tol: float = RANK_TOL) -> FileReport:
    """Load ``path`` and check it (OSError propagates: the caller reports it)."""
    loaded = load_spec(path)
    return _after_load(str(path), loaded, rank_tol)


def check_text(text: str, path: str = "<string>", *, rank_tol: float = RANK_TOL) -> FileReport:
    """Load spec text and check it."""
    return _after_load(path, load_spec_text(text, path), rank_tol)


def _after_load(path: str, loaded, rank_tol: float) -> FileReport:  # type: ignore[no-untyped-def]
    if loaded.formation is None or not loaded.ok:
        return FileReport(path=path, status=STATUS_ERROR,
                          findings=_sorted_findings(list(loaded.findings)))
    rep = check_formation(loaded.formation, rank_tol=rank_tol, path=path)
    if loaded.findings:
        all_f = _sorted_findings(list(loaded.findings) + list(rep.findings))
        status = STATUS_FAILED if any(f.severity == "error" for f in all_f) else rep.status
        return FileReport(**{**rep.__dict__, "findings": all_f, "status": status})
    return rep


# ------------------------------------------------------------------ findings
def _ids(formation: Formation, idx) -> str:  # type: ignore[no-untyped-def]
    return ", ".join(formation.agents[i].id for i in idx)


def _rigidity_findings(formation: Formation, gen: GenericRigidity,
                       inf: InfinitesimalRigidity | None) -> list[Finding]:
    out: list[Finding] = []
    cls = formation.formation_class
    if not gen.rigid:
        missing = gen.required_rank - gen.rank
        msg = (f"not rigid: the {cls} formation has generic rank {gen.rank} but needs "
               f"{gen.required_rank} (2n-{'2' if cls == 'heterogeneous' else '3'} for n = "
               f"{formation.n}); add {missing} independent constraint(s)")
        if inf is not None and inf.motions:
            msg += ". Non-trivial motions at the target shape: " + "; ".join(
                m.description for m in inf.motions[:3])
        out.append(Finding("rigidity-generic", "error", msg))
    elif inf is not None and not inf.rigid:
        msg = (f"the graph is generically rigid but the target shape is degenerate: rank "
               f"{inf.rank} of {inf.required_rank} at the realized positions (relative "
               f"singular-value tolerance {inf.rank_tol:g})")
        if inf.degenerate_agents:
            msg += ". " + "; ".join(d.message for d in inf.degenerate_agents)
        elif inf.motions:
            msg += ". Motions: " + "; ".join(m.description for m in inf.motions[:3])
        out.append(Finding("rigidity-degenerate", "error",
                           msg + "; move the agents off that special position"))
    if gen.redundant:
        keys = ", ".join(formation.edge_key(formation.edges[k]) for k in gen.redundant)
        out.append(Finding(
            "rigidity-redundant", "info",
            f"{len(gen.redundant)} redundant edge(s), implied by the edges before them: {keys}"))
    return out


def _persistence_findings(formation: Formation, gen: GenericRigidity,
                          per: Persistence) -> list[Finding]:
    out: list[Finding] = []
    if per.constraint_consistent is False:
        agents = per.breaking
        detail = "; ".join(
            f"{formation.agents[i].id} has out-degree {per.out_degree[i]}" for i in agents)
        first = next((e for e in formation.edges if e.tail in agents), None)
        out.append(Finding(
            "persistence-inconsistent", "error",
            f"not persistent: {detail}; an agent can keep at most two constraints in 2-D unless "
            "the others are implied. Reverse or remove edges so that each agent controls at "
            "most two",
            first.loc.line if first and first.loc else None,
            first.loc.column if first and first.loc else None))
    elif per.constraint_consistent is None:
        out.append(Finding("persistence-undecided", "warning", per.reason))
    if per.structure == "none" and gen.rigid and per.constraint_consistent:
        out.append(Finding("leader-none", "info",
                           f"no leader / co-leader structure: {per.reason}"))
    return out


# --------------------------------------------------------------------- JSON
def _f(x: float | None) -> float | None:
    if x is None:
        return None
    x = float(x)
    return x if np.isfinite(x) else None


def file_report_dict(rep: FileReport) -> dict[str, object]:
    """See :meth:`FileReport.to_dict`."""
    d: dict[str, object] = {
        "path": rep.path,
        "name": rep.name,
        "status": rep.status,
        "findings": [f.to_dict() for f in rep.findings],
        "rigidity": None,
        "persistence": None,
        "realization": None,
        "merge": None,
    }
    f = rep.formation
    if f is None:
        return d
    ids = f.ids
    gen, inf, per, shp, mer = rep.generic, rep.infinitesimal, rep.persistence, rep.shape, rep.merge
    assert gen is not None and per is not None and shp is not None and mer is not None
    d["rigidity"] = {
        "class": f.formation_class,
        "generically_rigid": bool(gen.rigid),
        "infinitesimally_rigid": None if inf is None else bool(inf.rigid),
        "rank": int(inf.rank) if inf is not None else int(gen.rank),
        "generic_rank": int(gen.rank),
        "required_rank": int(gen.required_rank),
        "edges": f.m,
        "minimal": bool(gen.minimal),
        "redundant_edges": [f.edge_key(f.edges[k]) for k in gen.redundant],
        "rank_tol": None if inf is None else float(inf.rank_tol),
        "smallest_singular_values": None if inf is None else [
            float(s) for s in inf.singular_values[-min(3, len(inf.singular_values)):]],
        "motions": [] if inf is None else [m.description for m in inf.motions],
    }
    d["persistence"] = {
        "constraint_consistent": per.constraint_consistent,
        "persistent": per.persistent,
        "out_degree": {ids[i]: int(v) for i, v in enumerate(per.out_degree)},
        "dof": {ids[i]: int(v) for i, v in enumerate(per.dof)},
        "total_dof": int(per.total_dof),
        "structure": per.structure,
        "leaders": [ids[i] for i in per.leaders],
        "reason": per.reason,
    }
    pos = shp.positions
    d["realization"] = {
        "count": int(shp.count),
        "continuum": not gen.rigid,
        "capped": bool(shp.capped),
        "selected": shp.selected,
        "method": shp.method,
        "positions": None if pos is None else {
            ids[i]: [float(pos[i, 0]), float(pos[i, 1])] for i in range(f.n)},
        "residual": _f(shp.residual),
        "sketch_deviation": _f(shp.sketch_deviation),
        "ambiguous": bool(shp.ambiguous),
    }
    d["merge"] = {
        "derived": bool(mer.derived),
        "valid": bool(mer.valid),
        "steps": [
            {
                "agents": [ids[i] for i in s.agents],
                "case": s.case,
                "edges": [f.edge_key(f.edges[k]) for k in s.edges],
                "via": [ids[i] for i in s.via],
                "group": s.group,
                "rigid": bool(s.rigid),
                "rank": int(s.rank),
                "required_rank": int(s.required_rank),
            }
            for s in mer.steps
        ],
    }
    return d
