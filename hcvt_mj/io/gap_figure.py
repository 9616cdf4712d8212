"""Where along a cycle a forward drive's gap to its bound builds up: one figure (PNG and SVG).

:func:`gap_figure`: the schedule's speed over the cycle (km/h) and, below it, the forward
drive's fuel less its bound's and less the followable schedule's, summed from the start
(:func:`hcvt_mj.bound.gap.cumulative`, g), the trace's decelerations shaded in both panels (the
phase the gap's split finds largest). Built from :mod:`hcvt_mj.io.figures`; ``python -m
validation.gap --figure STEM`` writes it.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from hcvt_mj.bound.gap import cumulative
from hcvt_mj.bound.optimum import Bound
from hcvt_mj.io.figures import Line, Panel, panel_figure, save_figure
from hcvt_mj.paper.cycles import Cycle


def gap_figure(stem: str | Path, cycle: Cycle, t: ArrayLike, rate: ArrayLike, bound: Bound,
               schedule: Bound, title: str) -> Sequence[Path]:
    """Write the figure (module docstring) to ``stem``.png and ``stem``.svg; returns the paths."""
    ends, to_bound, phase = cumulative(cycle, t, rate, bound)
    _, to_schedule, _ = cumulative(cycle, t, rate, schedule)
    decel = phase == "decel"
    panels = [
        Panel("the schedule's speed", "km/h", [Line(cycle.speed(ends) * 3.6, "schedule")],
              shade=decel, shade_label="decelerations", key="speed"),
        Panel("the forward drive's fuel less the bound's and the followable schedule's, summed",
              "g", [Line(to_bound, "less the bound's"),
                    Line(to_schedule, "less the schedule's", "simulated", "#e06c0a")],
              shade=decel, key="gap"),
    ]
    fig = panel_figure(ends, panels, xlabel="t [s]", title=title, panel_height=2.0)
    return save_figure(fig, stem)
