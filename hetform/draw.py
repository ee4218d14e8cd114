"""The drawing library under its documented name (docs/spec.md): a re-export of :mod:`hetform.render.draw`."""

from hetform.render.draw import (  # noqa: F401
    LABELS_MAX_AGENTS,
    draw_formation,
    draw_spec_formation,
    plot_basin,
    plot_trajectories,
)
