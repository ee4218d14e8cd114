"""Pictures: the formation as the paper draws it, trajectories, basin sweeps.

Three functions write one figure each and return a :class:`PlotInfo`:

- :func:`draw_formation` -- agents as discs coloured by sensing (distance
  blue, bearing red, the paper's colours), directed edges as arrows from the
  tail (the agent that acts) to the head, labelled with their constraint
  (``d=5`` or ``∠45°``), leaders ringed, the merge step of each agent beside it;
- :func:`plot_trajectories` -- as the paper's Fig. 6: one colour per agent, a
  circle at each start and a star at each end, the initial shape dashed, the
  final shape solid, the target shape (aligned to the final positions by the
  formation's trivial motions) dotted;
- :func:`plot_basin` -- the fraction of runs per outcome against the
  perturbation size.

:func:`draw_spec_formation` is what ``hetform draw`` runs: it chooses the
positions (the selected realization of :func:`hetform.geometry.shape.realize`, else the
sketch, else a circle, and says which in the title) and the merge order.

The format comes from the file's suffix (``.png``, ``.svg``, ``.pdf``).
matplotlib is imported inside the functions and used without pyplot's global
state (:class:`matplotlib.figure.Figure` on a
:class:`~matplotlib.backends.backend_agg.FigureCanvasAgg`), with matplotlib's
default style whatever the user's matplotlibrc says, and no timestamps in the
files, so the same input gives the same bytes.  Files are written atomically
(a temporary file in the same folder, then :func:`os.replace`): a failure
leaves no partial file.  That plumbing (formats, sizes, style, saving) is
:mod:`hetform.render.figure`; its public names are re-exported here.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from hetform.core.model import BEARING, DISTANCE, HETEROGENEOUS, Formation
from hetform.geometry.shape import align, realize
from hetform.geometry.structure import MergeResult, leader_structure, merge_order
from hetform.render.figure import (  # noqa: F401 -- FORMATS, DPI, MIN_SIDE_PX re-exported
    DPI,
    FORMATS,
    MIN_SIDE_PX,
    PlotInfo,
    checked_points,
    fit_size,
    new_figure,
    output_format,
    reproducible_style,
    save_figure,
)

#: Long side of a formation picture, in pixels.
FORMATION_LONG_PX = 900
#: Above this many agents :func:`draw_formation` leaves out the agent, edge and
#: step labels by default (they would cover the picture).
LABELS_MAX_AGENTS = 30
#: Most points drawn per agent trajectory; longer runs are subsampled evenly
#: (first and last point always kept).
TRAJECTORY_MAX_POINTS = 2000
#: Colours of the paper (TikZ blue!60!white, red!60!white): distance and bearing agents.
SENSING_COLOURS = {DISTANCE: "#6666ff", BEARING: "#ff6666"}
#: Arrow colours by the sensing of the tail (the agent that keeps the constraint).
EDGE_COLOURS = {DISTANCE: "#1f3fbf", BEARING: "#bf1f1f"}
#: Ring colours of agents with free DOF: 2 DOF (leader), 1 DOF (co-leader / first follower).
LEADER_COLOURS = {2: "black", 1: "#e08000"}
#: Agent colours of the paper's Fig. 6 (R1..R6); more agents use tab20, then turbo.
PAPER_AGENT_COLOURS = ("blue", "green", "red", "#e6c200", "magenta", "cyan")
#: Curvature (matplotlib ``arc3`` rad) of the two arrows of a pair of opposite edges.
OPPOSITE_EDGE_RAD = 0.18


def _agent_colours(n: int) -> list[Any]:
    """One distinct colour per agent: the paper's six, then tab20, then turbo."""
    import matplotlib

    if n <= len(PAPER_AGENT_COLOURS):
        return list(PAPER_AGENT_COLOURS[:n])
    if n <= 20:
        cmap = matplotlib.colormaps["tab20"]
        return [cmap(i) for i in range(n)]
    cmap = matplotlib.colormaps["turbo"]
    return [cmap(0.05 + 0.9 * i / (n - 1)) for i in range(n)]


# -------------------------------------------------------------- formation
def edge_label(formation: Formation, k: int) -> str:
    """The constraint of edge ``k`` as drawn: ``d=5`` or ``∠-45°`` (bearing angle from +x).

    Examples
    --------
    >>> from hetform.core.model import make_formation
    >>> f = make_formation([("A", "distance", (0, 0)), ("B", "bearing", (1, 1))],
    ...                    [("A", "B", 2.0), ("B", "A")])
    >>> edge_label(f, 0), edge_label(f, 1)
    ('d=2', '∠-135°')
    """
    e = formation.edges[k]
    if e.kind == DISTANCE:
        assert e.distance is not None
        return f"d={e.distance:.4g}"
    assert e.bearing is not None
    angle = math.degrees(math.atan2(e.bearing[1], e.bearing[0]))
    return f"∠{round(angle, 1) + 0.0:g}°"


def _roles(formation: Formation) -> tuple[tuple[int, ...], str, dict[int, str]]:
    """Per-agent DOF, the leader structure, and the legend name of each DOF value."""
    dof = tuple(max(0, 2 - d) for d in formation.out_degree())
    structure, _ = leader_structure(formation.formation_class, dof, formation.edges)
    if formation.formation_class == HETEROGENEOUS or structure == "three-coleaders":
        one = "co-leader"
    elif structure == "leader-first-follower":
        one = "first follower"
    elif structure == "leader-remote-follower":
        one = "remote follower"
    else:
        one = "1 free DOF"
    return dof, structure, {2: "leader", 1: one}


def merge_steps(formation: Formation, merge: MergeResult) -> list[int | None]:
    """The merge step (0 = the core) at which each agent joins, None if it never does."""
    step: list[int | None] = [None] * formation.n
    for s, st in enumerate(merge.steps):
        for i in st.agents:
            step[i] = s
    return step


def draw_formation(
    formation: Formation,
    positions: np.ndarray,
    path: str | os.PathLike[str],
    *,
    merge: MergeResult | None = None,
    title: str | None = None,
    labels: bool | None = None,
) -> PlotInfo:
    """Draw ``formation`` at ``positions`` as the paper draws it and write it to ``path``.

    Parameters
    ----------
    formation : Formation
    positions : ndarray, shape (n, 2)
        Where to draw the agents (normally the target shape, the selected
        realization of :func:`hetform.geometry.shape.realize`).
    path : str or PathLike
        ``.png``, ``.svg`` or ``.pdf``.
    merge : MergeResult, optional
        When given (and labels are on), each agent carries the number of the
        merge step at which it joins (``s0`` = the core).
    title : str, optional
        Default: the name, size and leader structure of the formation.
    labels : bool, optional
        Agent ids, edge constraints and step numbers.  Default: on up to
        :data:`LABELS_MAX_AGENTS` agents.

    Returns
    -------
    PlotInfo
        ``artists`` is ``n`` discs + ``m`` arrows + one ring per agent with free
        DOF, plus with labels ``n`` ids + ``m`` edge labels + (with ``merge``)
        one step number per agent that joins in some step.

    Raises
    ------
    ValueError
        Unknown suffix, or ``positions`` of the wrong shape or not finite.
    OSError
        When the file cannot be written (nothing is left behind).

    Notes
    -----
    In the SVG every drawn element has an id: ``agent-i``, ``leader-i``,
    ``edge-k``, ``label-k``, ``id-i``, ``step-i`` (agent and edge indices in
    spec order).  An arrow goes from the tail, the agent that measures and
    keeps the constraint, to the head; its colour is the tail's sensing.  The
    two edges of an opposite pair are drawn as arcs so both show.  Agents with
    free DOF (``2 - out-degree``) are ringed: black for the leader (2 DOF),
    orange for a co-leader or first follower (1 DOF).
    """
    fmt = output_format(path)
    n, m = formation.n, formation.m
    p = checked_points("positions", positions, n)
    if labels is None:
        labels = n <= LABELS_MAX_AGENTS
    dof, structure, role = _roles(formation)
    steps = merge_steps(formation, merge) if merge is not None else None
    if title is None:
        title = f"{formation.name}: {n} agents, {m} edges, {formation.formation_class}, {structure}"
    width, height, pad = fit_size(p, FORMATION_LONG_PX)
    ms = float(np.clip(110.0 / math.sqrt(max(n, 1)), 5.0, 18.0))  # disc diameter, points
    with reproducible_style():
        fig = new_figure(width, height)
        ax = _formation_axes(fig, p, pad)
        font = 9.0 if n <= 12 else 7.0
        _draw_agents(ax, formation, p, dof, ms)
        _draw_edges(ax, formation, p, dof, ms, font, labels)
        if labels:
            _draw_agent_labels(ax, formation, p, steps, ms, font)
        _formation_legend(ax, formation, dof, role, labels and steps is not None)
        ax.set_title(title, fontsize=10)
        return save_figure(fig, ax, path, fmt)


def _formation_axes(fig: Any, p: np.ndarray, pad: float) -> Any:
    """Equal-aspect axes without frame or ticks spanning the positions ``p`` plus ``pad``."""
    ax = fig.add_axes((0.03, 0.1, 0.94, 0.82))
    ax.set_aspect("equal", adjustable="box")
    ax.set_axis_off()
    lo, hi = p.min(axis=0) - pad, p.max(axis=0) + pad
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    return ax


def _draw_agents(
    ax: Any, formation: Formation, p: np.ndarray, dof: Sequence[int], ms: float
) -> None:
    """One disc per agent coloured by its sensing, ringed when it has free DOF."""
    for i, a in enumerate(formation.agents):
        ax.plot(
            [p[i, 0]],
            [p[i, 1]],
            ls="none",
            marker="o",
            ms=ms,
            mfc=SENSING_COLOURS[a.sensing],
            mec="black",
            mew=0.8,
            zorder=4,
            gid=f"agent-{i}",
        )
        if dof[i] > 0:
            ax.plot(
                [p[i, 0]],
                [p[i, 1]],
                ls="none",
                marker="o",
                ms=ms * 1.55,
                mfc="none",
                mec=LEADER_COLOURS[min(dof[i], 2)],
                mew=2.0,
                zorder=5,
                gid=f"leader-{i}",
            )


def _draw_edges(
    ax: Any,
    formation: Formation,
    p: np.ndarray,
    dof: Sequence[int],
    ms: float,
    font: float,
    labels: bool,
) -> None:
    """One arrow per edge, tail to head (arcs for opposite pairs), each with its label."""
    from matplotlib.patches import FancyArrowPatch

    n = formation.n
    pairs = {(e.tail, e.head) for e in formation.edges}
    for k, e in enumerate(formation.edges):
        rad = OPPOSITE_EDGE_RAD if (e.head, e.tail) in pairs and e.tail != e.head else 0.0
        ring = 1.55 if dof[e.head] > 0 else 1.0
        ax.add_patch(
            FancyArrowPatch(
                tuple(p[e.tail]),
                tuple(p[e.head]),
                arrowstyle="-|>",
                mutation_scale=8 + ms * 0.4,
                shrinkA=ms / 2,
                shrinkB=ms * ring / 2 + 1,
                connectionstyle=f"arc3,rad={rad}",
                color=EDGE_COLOURS[e.kind],
                lw=1.3 if n <= LABELS_MAX_AGENTS else 0.8,
                zorder=2,
                gid=f"edge-{k}",
            )
        )
        if labels:
            a_, b_ = p[e.tail], p[e.head]
            mid = (a_ + b_) / 2 + 0.5 * rad * np.array([b_[1] - a_[1], a_[0] - b_[0]])
            ax.text(
                float(mid[0]),
                float(mid[1]),
                edge_label(formation, k),
                fontsize=font - 1,
                color=EDGE_COLOURS[e.kind],
                ha="center",
                va="center",
                zorder=5,
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.8},
                gid=f"label-{k}",
            )


def _draw_agent_labels(
    ax: Any,
    formation: Formation,
    p: np.ndarray,
    steps: Sequence[int | None] | None,
    ms: float,
    font: float,
) -> None:
    """Each agent's id above right of it and (with ``steps``) its merge step below left."""
    for i, a in enumerate(formation.agents):
        ax.annotate(
            a.id,
            (float(p[i, 0]), float(p[i, 1])),
            xytext=(0.8 * ms, 0.8 * ms),
            textcoords="offset points",
            fontsize=font,
            fontweight="bold",
            ha="left",
            va="bottom",
            zorder=6,
            gid=f"id-{i}",
        )
        if steps is not None and steps[i] is not None:
            ax.annotate(
                f"s{steps[i]}",
                (float(p[i, 0]), float(p[i, 1])),
                xytext=(-0.8 * ms, -0.8 * ms),
                textcoords="offset points",
                fontsize=font - 1,
                color="#404040",
                style="italic",
                ha="right",
                va="top",
                zorder=6,
                gid=f"step-{i}",
            )


def _formation_legend(
    ax: Any, formation: Formation, dof: Sequence[int], role: Mapping[int, str], steps: bool
) -> None:
    """Legend below the picture: the sensings, edge kinds and DOF roles present (and steps)."""
    from matplotlib.lines import Line2D

    sensed = {a.sensing for a in formation.agents}
    kinds = {e.kind for e in formation.edges}
    handles, names = [], []
    for s in (DISTANCE, BEARING):
        if s in sensed:
            handles.append(
                Line2D([], [], ls="none", marker="o", ms=9, mfc=SENSING_COLOURS[s], mec="black")
            )
            names.append(f"{s} agent")
    for s in (DISTANCE, BEARING):
        if s in kinds:
            handles.append(Line2D([], [], color=EDGE_COLOURS[s], lw=1.5, marker=">", ms=5))
            names.append(f"{s} edge (tail acts)")
    for d in (2, 1):
        if d in dof:
            handles.append(
                Line2D([], [], ls="none", marker="o", ms=12, mfc="none", mec=LEADER_COLOURS[d])
            )
            names.append(f"{role[d]} ({d} DOF)")
    if steps:
        handles.append(Line2D([], [], ls="none"))
        names.append("sN: joins at merge step N")
    ax.legend(
        handles,
        names,
        loc="upper center",
        bbox_to_anchor=(0.5, 0.0),
        ncol=min(len(names), 4),
        fontsize=8,
        frameon=False,
    )


def formation_positions(formation: Formation) -> tuple[np.ndarray, str]:
    """Where to draw ``formation``: ``(positions, source)``.

    ``source`` is ``"realization"`` (the selected realization of
    :func:`hetform.geometry.shape.realize`), ``"sketch"`` (no realization: the spec's
    positions) or ``"circle"`` (neither: agents evenly on a unit circle).
    """
    shape = realize(formation)
    if shape.positions is not None:
        return np.asarray(shape.positions, dtype=float), "realization"
    sketch = formation.sketch()
    if sketch is not None:
        return sketch, "sketch"
    t = 2 * np.pi * np.arange(formation.n) / max(formation.n, 1)
    return np.column_stack([np.cos(t), np.sin(t)]), "circle"


def draw_spec_formation(
    formation: Formation,
    path: str | os.PathLike[str],
    *,
    title: str | None = None,
    labels: bool | None = None,
) -> tuple[PlotInfo, str]:
    """What ``hetform draw`` does: positions, merge order, then :func:`draw_formation`.

    Returns the :class:`PlotInfo` and the source of the positions (see
    :func:`formation_positions`).  Without a realization the default title
    says that the sketch (or a circle) is drawn instead of the target shape.
    """
    output_format(path)  # fail before any work
    pos, source = formation_positions(formation)
    merge = merge_order(formation)
    if title is None:
        _, structure, _ = _roles(formation)
        title = (
            f"{formation.name}: {formation.n} agents, {formation.m} edges, "
            f"{formation.formation_class}, {structure}"
        )
        if source == "sketch":
            title += " (no realization: the sketch is drawn)"
        elif source == "circle":
            title += " (no realization, no positions: agents on a circle)"
    info = draw_formation(
        formation, pos, path, merge=merge if merge.steps else None, title=title, labels=labels
    )
    return info, source


# ----------------------------------------------------------- trajectories
def _subsample(t_len: int) -> np.ndarray:
    if t_len <= TRAJECTORY_MAX_POINTS:
        return np.arange(t_len)
    return np.unique(np.linspace(0, t_len - 1, TRAJECTORY_MAX_POINTS).round().astype(int))


def plot_trajectories(
    formation: Formation,
    target: np.ndarray,
    runs: Sequence[np.ndarray],
    path: str | os.PathLike[str],
    *,
    title: str | None = None,
) -> PlotInfo:
    """Agent trajectories as in the paper's Fig. 6, written to ``path``.

    Parameters
    ----------
    formation : Formation
    target : ndarray, shape (n, 2)
        The target shape; drawn dotted, aligned (by the formation's trivial
        motions, :func:`hetform.geometry.constraints.align`) to each run's final positions,
        so a run that converged ends on it.
    runs : sequence of ndarray, each of shape (T_r, n, 2)
        Positions over time, agents in formation order, ``T_r >= 1``.
    path : str or PathLike
        ``.png``, ``.svg`` or ``.pdf``.
    title : str, optional

    Returns
    -------
    PlotInfo
        ``artists`` per run: ``n`` trajectory lines + 1 set of start circles
        + 1 set of end stars, plus, when the formation has edges, the initial
        shape (dashed), the final shape (solid) and the aligned target (dotted).

    Raises
    ------
    ValueError
        Unknown suffix, no runs, a run or the target of the wrong shape, a
        non-finite target or non-finite initial positions.

    Notes
    -----
    One colour per agent (the paper's blue, green, red, yellow, magenta, cyan
    for up to six agents).  A run that becomes non-finite (diverged) is drawn
    up to its last finite step, which is marked with a cross, not a star.  At most :data:`TRAJECTORY_MAX_POINTS` points per
    trajectory are drawn.  SVG ids: ``traj-r-i``, ``start-r``, ``end-r``,
    ``initial-r``, ``final-r``, ``target-r`` (run ``r``, agent ``i``).
    """
    fmt = output_format(path)
    n = formation.n
    tgt = checked_points("target", target, n)
    arrs, stopped = _drawable_runs(runs, n)
    seg_idx = [(e.tail, e.head) for e in formation.edges]
    aligned = [align(formation.formation_class, tgt, a[-1]) for a in arrs]
    every = np.concatenate([a.reshape(-1, 2) for a in arrs] + aligned)
    width, height, pad = fit_size(every, FORMATION_LONG_PX)
    colours = _agent_colours(n)
    if title is None:
        title = f"{formation.name}: trajectories of {n} agents" + (
            f", {len(arrs)} runs" if len(arrs) > 1 else ""
        )
    with reproducible_style():
        fig = new_figure(width, height)
        ax = _trajectory_axes(fig, every, pad)
        lw = 1.5 if n <= LABELS_MAX_AGENTS else 0.7
        for r, a in enumerate(arrs):
            _draw_run(ax, r, a, colours, lw, r in stopped)
            if seg_idx:
                _draw_run_shapes(ax, r, a, aligned[r], seg_idx)
        _trajectory_legend(ax, formation, colours, bool(stopped), bool(seg_idx))
        ax.set_title(title, fontsize=10)
        ax.tick_params(labelsize=8)
        return save_figure(fig, ax, path, fmt)


def _drawable_runs(runs: Sequence[np.ndarray], n: int) -> tuple[list[np.ndarray], set[int]]:
    """The runs as float arrays, each cut at its first non-finite step, and which were cut.

    Raises
    ------
    ValueError
        No runs, a run of the wrong shape, or non-finite initial positions.
    """
    arrs: list[np.ndarray] = []
    stopped: set[int] = set()
    if len(runs) == 0:
        raise ValueError("runs is empty: give at least one trajectory")
    for r, run in enumerate(runs):
        a = np.asarray(run, dtype=float)
        if a.ndim != 3 or a.shape[1:] != (n, 2) or a.shape[0] < 1:
            raise ValueError(f"run {r} must have shape (T, {n}, 2) with T >= 1, not {a.shape}")
        finite = np.all(np.isfinite(a), axis=(1, 2))
        if not finite[0]:
            raise ValueError(f"run {r} has non-finite initial positions")
        if not finite.all():  # a diverged run: draw it up to its last finite step
            a = a[: int(np.argmin(finite))]
            stopped.add(r)
        arrs.append(a)
    return arrs, stopped


def _trajectory_axes(fig: Any, every: np.ndarray, pad: float) -> Any:
    """Equal-aspect axes spanning the points ``every`` plus ``pad``."""
    ax = fig.add_axes((0.08, 0.12, 0.88, 0.8))
    ax.set_aspect("equal", adjustable="box")
    lo, hi = every.min(axis=0) - pad, every.max(axis=0) + pad
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    return ax


def _draw_run(
    ax: Any, r: int, a: np.ndarray, colours: Sequence[Any], lw: float, stopped: bool
) -> None:
    """Run ``r``: one line per agent, circles at the starts, stars (crosses: stopped) at the ends."""
    n = a.shape[1]
    keep = _subsample(a.shape[0])
    for i in range(n):
        ax.plot(a[keep, i, 0], a[keep, i, 1], color=colours[i], lw=lw, gid=f"traj-{r}-{i}")
    ax.scatter(
        a[0, :, 0],
        a[0, :, 1],
        s=36,
        facecolors="none",
        edgecolors=colours,
        linewidths=1.2,
        zorder=4,
        gid=f"start-{r}",
    )
    ax.scatter(
        a[-1, :, 0],
        a[-1, :, 1],
        s=90 if not stopped else 60,
        marker="*" if not stopped else "x",
        c=colours,
        zorder=5,
        gid=f"end-{r}",
    )


def _draw_run_shapes(
    ax: Any, r: int, a: np.ndarray, aligned: np.ndarray, seg_idx: Sequence[tuple[int, int]]
) -> None:
    """Run ``r``'s initial shape (dashed), final shape (solid) and aligned target (dotted)."""
    from matplotlib.collections import LineCollection

    for name, pts, style, colour in (
        ("initial", a[0], "--", "0.35"),
        ("final", a[-1], "-", "0.1"),
        ("target", aligned, ":", "#2ca02c"),
    ):
        ax.add_collection(
            LineCollection(
                [(pts[i], pts[j]) for i, j in seg_idx],
                linestyles=style,
                colors=colour,
                linewidths=0.9 if name != "target" else 1.4,
                zorder=3,
                gid=f"{name}-{r}",
            )
        )


def _trajectory_legend(
    ax: Any, formation: Formation, colours: Sequence[Any], stopped: bool, shapes: bool
) -> None:
    """Legend below the axes: start, end (last finite position), the shapes, the agents."""
    from matplotlib.lines import Line2D

    n = formation.n
    handles: list[Any] = [
        Line2D([], [], ls="none", marker="o", mfc="none", mec="0.2", ms=7),
        Line2D([], [], ls="none", marker="*", color="0.2", ms=10),
    ]
    names = ["start", "end"]
    if stopped:
        handles.append(Line2D([], [], ls="none", marker="x", color="0.2", ms=8))
        names.append("last finite position")
    if shapes:
        handles += [
            Line2D([], [], ls="--", color="0.35"),
            Line2D([], [], ls="-", color="0.1"),
            Line2D([], [], ls=":", color="#2ca02c", lw=1.4),
        ]
        names += ["initial shape", "final shape", "target (aligned to the end)"]
    if n <= 12:
        handles += [Line2D([], [], color=colours[i], lw=2.5) for i in range(n)]
        names += list(formation.ids)
    ax.legend(
        handles,
        names,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.06),
        ncol=min(len(names), 6),
        fontsize=8,
        frameon=False,
    )


# ------------------------------------------------------------------ basin
def plot_basin(
    sigmas: Sequence[float],
    fractions: Mapping[str, Sequence[float]],
    path: str | os.PathLike[str],
    *,
    title: str | None = None,
    xlabel: str = "perturbation σ (relative to the target's diameter)",
) -> PlotInfo:
    """Fraction of runs per outcome against the perturbation size, written to ``path``.

    Parameters
    ----------
    sigmas : sequence of float
        The perturbation sizes (x axis), finite, at least one.
    fractions : mapping of str to sequence of float
        Outcome name -> fraction of runs per sigma (same length as
        ``sigmas``), each in [0, 1].  One line per outcome, in mapping order.
    path : str or PathLike
        ``.png``, ``.svg`` or ``.pdf``.
    title, xlabel : str, optional

    Returns
    -------
    PlotInfo
        ``artists`` = the number of outcomes (one line with markers each).

    Raises
    ------
    ValueError
        Unknown suffix, no sigmas or outcomes, lengths that differ, values
        that are not finite or fractions outside [0, 1].

    Notes
    -----
    SVG ids: ``outcome-k`` for the k-th outcome.
    """
    fmt = output_format(path)
    x = np.asarray(sigmas, dtype=float)
    if x.ndim != 1 or x.size == 0 or not np.all(np.isfinite(x)):
        raise ValueError("sigmas must be a non-empty sequence of finite numbers")
    if not fractions:
        raise ValueError("fractions is empty: give at least one outcome")
    ys: list[np.ndarray] = []
    for name, vals in fractions.items():
        y = np.asarray(vals, dtype=float)
        if y.shape != x.shape:
            raise ValueError(
                f"outcome {name!r} has {y.size} fractions for {x.size} sigmas; give one per sigma"
            )
        if not np.all(np.isfinite(y)) or np.any(y < 0) or np.any(y > 1):
            raise ValueError(f"outcome {name!r}: fractions must lie in [0, 1]")
        ys.append(y)
    order = np.argsort(x, kind="stable")
    with reproducible_style():
        import matplotlib

        fig = new_figure(800, 500)
        ax = fig.add_axes((0.1, 0.12, 0.62, 0.78))
        cmap = matplotlib.colormaps["tab10"]
        for k, (name, y) in enumerate(zip(fractions, ys)):
            ax.plot(
                x[order],
                y[order],
                marker="o",
                ms=5,
                lw=1.6,
                color=cmap(k % 10),
                label=name,
                gid=f"outcome-{k}",
            )
        ax.set_ylim(-0.03, 1.03)
        ax.set_xlabel(xlabel, fontsize=9)
        ax.set_ylabel("fraction of runs", fontsize=9)
        ax.grid(True, color="0.9")
        ax.tick_params(labelsize=8)
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
        ax.set_title(title or "outcome of perturbed runs", fontsize=10)
        return save_figure(fig, ax, path, fmt)
