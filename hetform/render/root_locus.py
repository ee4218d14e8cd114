"""Root-locus pictures of the merge steps (``hetform gains --plot DIR``).

Two panels per step, the picture a control engineer reads: left, the eigenvalues of the merged
formation's reduced matrix in the complex plane as the step's gain ``k`` sweeps the search
range, coloured by ``log10 k``, with the imaginary axis and the eigenvalues at the chosen gain
marked; right, the spectral abscissa against ``k`` (log axis) with the stabilizing intervals
shaded and the chosen gain marked -- where the abscissa is below zero the merged formation is
stable.  The data come from :mod:`hetform.synthesis.root_locus`.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from hetform.core.model import Formation
from hetform.render.figure import (
    PlotInfo,
    new_figure,
    output_format,
    reproducible_style,
    save_figure,
)
from hetform.synthesis.root_locus import RootLocus

#: The complex-plane panel spans this many times the largest eigenvalue modulus at the chosen
#: gain (the branches that large gains send far into the left half-plane are cut off).
ZOOM = 1.6


def plot_root_locus(
    locus: RootLocus,
    formation: Formation,
    path: str | os.PathLike[str],
    *,
    title: str | None = None,
) -> PlotInfo:
    """Draw ``locus`` (both panels) to ``path`` (.png, .svg or .pdf), atomically.

    SVG ids: ``locus`` (the eigenvalue cloud), ``chosen`` (the eigenvalues at the chosen
    gain), ``abscissa`` (the curve), ``interval-k`` (the k-th stabilizing interval).
    """
    fmt = output_format(path)
    with reproducible_style():
        import matplotlib
        from matplotlib.colors import Normalize

        fig = new_figure(1100, 480)
        ax = fig.add_axes((0.07, 0.12, 0.4, 0.76))
        bx = fig.add_axes((0.58, 0.12, 0.4, 0.76))
        lo, hi = locus.search_range
        norm = Normalize(math.log10(lo), math.log10(hi))
        cmap = matplotlib.colormaps["viridis"]
        _eigenvalue_panel(ax, locus, norm, cmap)
        _abscissa_panel(bx, locus)
        sm = matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap)
        bar = fig.colorbar(sm, ax=ax, fraction=0.05, pad=0.02)
        bar.set_label("log10 k", fontsize=8)
        bar.ax.tick_params(labelsize=7)
        names = ", ".join(formation.ids[a] for a in locus.agents)
        fig.suptitle(
            title or f"{formation.name}: step {locus.step} ({locus.case}, joining {names})",
            fontsize=10,
        )
        return save_figure(fig, ax, path, fmt)


def _eigenvalue_panel(ax, locus: RootLocus, norm, cmap) -> None:  # type: ignore[no-untyped-def]
    """Eigenvalues in the complex plane, one colour per gain; the imaginary axis; the chosen
    gain's eigenvalues as open circles."""
    lam = locus.eigenvalues
    logk = np.repeat(np.log10(locus.gains), lam.shape[1])
    ax.axvline(0.0, color="0.35", lw=0.9, zorder=1)
    ax.axhline(0.0, color="0.85", lw=0.6, zorder=0)
    ax.scatter(
        lam.real.ravel(), lam.imag.ravel(), c=logk, cmap=cmap, norm=norm, s=5, lw=0, zorder=2,
        gid="locus",
    )  # fmt: skip
    if locus.chosen is not None:
        i = locus.chosen_index
        ax.scatter(
            lam[i].real, lam[i].imag, s=36, facecolors="none", edgecolors="crimson", lw=1.2,
            zorder=3, gid="chosen", label=f"k = {locus.chosen:.4g} (chosen)",
        )  # fmt: skip
        ax.legend(loc="best", fontsize=8, frameon=False)
    _zoom(ax, locus)
    ax.set_xlabel("Re λ", fontsize=9)
    ax.set_ylabel("Im λ", fontsize=9)
    ax.tick_params(labelsize=8)
    ax.set_title("eigenvalues of A(k) (reduced, trivial motions removed)", fontsize=9)


def _zoom(ax, locus: RootLocus) -> None:  # type: ignore[no-untyped-def]
    """Show the plane around the operating point: ``ZOOM`` times the largest eigenvalue modulus
    at the chosen gain (or at the middle of the sweep); the count of eigenvalues outside is
    written in the corner (large gains push some far into the left half-plane)."""
    lam = locus.eigenvalues
    if lam.size == 0:
        return
    i = locus.chosen_index
    r = ZOOM * float(np.max(np.abs(lam[i]))) or 1.0
    outside = int(np.sum((np.abs(lam.real) > r) | (np.abs(lam.imag) > r)))
    ax.set_xlim(-r, 0.2 * r)
    ax.set_ylim(-r, r)
    if outside:
        ax.text(
            0.02, 0.02, f"{outside} of {lam.size} points outside this window",
            transform=ax.transAxes, fontsize=7, color="0.4",
        )  # fmt: skip


def _abscissa_panel(ax, locus: RootLocus) -> None:  # type: ignore[no-untyped-def]
    """Spectral abscissa against k (log), the stabilizing intervals shaded, the chosen gain."""
    lo, hi = locus.search_range
    for j, iv in enumerate(locus.intervals):
        ax.axvspan(
            lo if iv.low is None else iv.low, hi if iv.high is None else iv.high,
            color="#d9f0d3", zorder=0, gid=f"interval-{j}",
            label="stabilizing k" if j == 0 else None,
        )  # fmt: skip
    ax.plot(locus.gains, locus.abscissa, color="#1f4e79", lw=1.5, zorder=2, gid="abscissa")
    ax.axhline(0.0, color="0.35", lw=0.9, zorder=1)
    if locus.chosen is not None:
        ax.axvline(locus.chosen, color="crimson", lw=1.0, ls="--", zorder=3, label="chosen k")
    ax.set_xscale("log")
    ax.set_xlim(lo, hi)
    ax.set_xlabel("gain k of the step's new edges", fontsize=9)
    ax.set_ylabel("spectral abscissa max Re λ", fontsize=9)
    ax.tick_params(labelsize=8)
    ax.grid(True, color="0.92")
    ax.legend(loc="best", fontsize=8, frameon=False)
    ax.set_title("stable where the abscissa is below 0", fontsize=9)


def locus_filename(locus: RootLocus) -> str:
    """``step-<index>.png``: the file name of a step's picture in ``--plot DIR``."""
    return f"step-{locus.step}.png"


def plot_root_loci(
    loci: list[RootLocus], formation: Formation, folder: str | os.PathLike[str]
) -> list[Path]:
    """Every locus as ``folder/step-<i>.png`` (the folder is created); the paths written."""
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for locus in loci:
        p = out / locus_filename(locus)
        plot_root_locus(locus, formation, p)
        paths.append(p)
    return paths
