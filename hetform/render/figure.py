"""Figure plumbing of the pictures of :mod:`hetform.render.draw`: formats, sizes, style, saving.

matplotlib is imported inside the functions and used without pyplot's global state
(:class:`matplotlib.figure.Figure` on a
:class:`~matplotlib.backends.backend_agg.FigureCanvasAgg`), with matplotlib's default
style whatever the user's matplotlibrc says, and no timestamps in the files, so the same
input gives the same bytes.  Files are written atomically (:func:`save_figure`).  The
public names are re-exported by :mod:`hetform.render.draw`.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hetform.io.writespec import write_atomic

#: Suffix -> matplotlib format name.
FORMATS = {".png": "png", ".svg": "svg", ".pdf": "pdf"}
#: Resolution of the saved figures (pixels per inch); sizes below are in pixels at this dpi.
DPI = 100
#: Shortest side of any picture, in pixels (very flat shapes still get room).
MIN_SIDE_PX = 500

# rc settings that make the output reproducible: fixed SVG id salt, text as paths.
_RC: dict[str, Any] = {"svg.hashsalt": "hetform", "svg.fonttype": "path", "pdf.fonttype": 42}
_METADATA: dict[str, dict[str, Any]] = {
    "png": {"Software": None},
    "svg": {"Date": None, "Creator": None},
    "pdf": {"CreationDate": None, "ModDate": None, "Creator": None, "Producer": None},
}


@dataclass(frozen=True)
class PlotInfo:
    """What a plotting function wrote.

    Attributes
    ----------
    path : str
        The file written.
    width_px, height_px : int
        Figure size in pixels at :data:`DPI` (the PNG's size; an SVG or PDF
        has ``width_px * 72 / DPI`` points).
    artists : int
        Number of data artists drawn in the axes (lines, markers, arrows,
        patches, texts, collections; not the title, axis labels or legend).
    """

    path: str
    width_px: int
    height_px: int
    artists: int


# ------------------------------------------------------------------ plumbing
def output_format(path: str | os.PathLike[str]) -> str:
    """``"png"``, ``"svg"`` or ``"pdf"`` from the suffix of ``path`` (case-insensitive).

    Raises
    ------
    ValueError
        For any other suffix.
    """
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        shown = f"'{Path(path).suffix}'" if Path(path).suffix else "no suffix"
        raise ValueError(f"{os.fspath(path)}: cannot draw to {shown}: write .png, .svg or .pdf")
    return FORMATS[suffix]


@contextmanager
def reproducible_style() -> Iterator[None]:
    """matplotlib's default style plus :data:`_RC`, restored afterwards."""
    import matplotlib

    with matplotlib.rc_context():
        matplotlib.rcdefaults()
        params: Any = matplotlib.rcParams  # its stub types keys as literals
        params.update(_RC)
        yield


def new_figure(width_px: int, height_px: int) -> Any:
    """A pyplot-free figure of the given pixel size at :data:`DPI`."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_px / DPI, height_px / DPI), dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def _data_artists(ax: Any) -> int:
    """Data artists in ``ax``: lines, patches, texts and collections."""
    return len(ax.lines) + len(ax.patches) + len(ax.texts) + len(ax.collections)


def save_figure(fig: Any, ax: Any, path: str | os.PathLike[str], fmt: str) -> PlotInfo:
    """Write ``fig`` atomically to ``path`` in format ``fmt``; free the figure."""
    try:
        write_atomic(path, lambda fh: fig.savefig(fh, format=fmt, dpi=DPI, metadata=_METADATA[fmt]))
        w, h = (round(float(v) * DPI) for v in fig.get_size_inches())
        return PlotInfo(os.fspath(path), int(w), int(h), _data_artists(ax))
    finally:
        fig.clear()


def fit_size(points: np.ndarray, long_px: int) -> tuple[int, int, float]:
    """``(width_px, height_px, pad)`` for an equal-aspect picture of ``points``."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    ext = hi - lo
    span = float(max(ext.max(), 1e-12))
    w = max(float(ext[0]), 0.25 * span)
    h = max(float(ext[1]), 0.25 * span)
    if w >= h:
        width, height = long_px, max(MIN_SIDE_PX, round(long_px * h / w))
    else:
        width, height = max(MIN_SIDE_PX, round(long_px * w / h)), long_px
    return int(width), int(height), 0.12 * span if span > 1e-12 else 1.0


def checked_points(name: str, p: np.ndarray, n: int) -> np.ndarray:
    """``p`` as a float array of shape ``(n, 2)``; ValueError (naming ``name``) otherwise."""
    a = np.asarray(p, dtype=float)
    if a.shape != (n, 2):
        raise ValueError(f"{name} must have shape ({n}, 2), not {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} has non-finite coordinates")
    return a
