"""The paper's studies: section 9.1 (Fig. 8, `hexapod.studies.circle`), section 10.1
(Fig. 10, `hexapod.studies.friction`), and control in the loop on the same circle
(`hexapod.studies.control`). `hexapod study circle|friction|control` runs them."""

from __future__ import annotations

from . import circle, control, friction
from .circle import (
    COMPONENT_LABELS,
    COMPONENTS,
    CircleStudy,
    circle_study,
    csv_columns,
    format_summary,
    plot_fig8,
    plotting_available,
    write_csv,
)
from .control import ControlStudy, control_study
from .friction import FrictionStudy, friction_study, plot_fig10

__all__ = [
    "COMPONENTS",
    "COMPONENT_LABELS",
    "CircleStudy",
    "ControlStudy",
    "FrictionStudy",
    "circle",
    "circle_study",
    "control",
    "control_study",
    "csv_columns",
    "format_summary",
    "friction",
    "friction_study",
    "plot_fig8",
    "plot_fig10",
    "plotting_available",
    "write_csv",
]
