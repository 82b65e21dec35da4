"""The spatial subsystem: where each foot goes (DESIGN.md section 1).

* :mod:`cpgait.spatial.trajectories` - parametric foot paths (Model 3, shapes of section 3.1).
* :mod:`cpgait.spatial.ffnn` - the feed-forward network of Models 1 and 2 and its training.
"""

from .trajectories import (
    SHAPES,
    SUPPORT_END,
    FootPath,
    foot_offset,
    foot_targets_body,
    max_reach,
    support_speed,
)

__all__ = [
    "SHAPES",
    "SUPPORT_END",
    "FootPath",
    "foot_offset",
    "foot_targets_body",
    "max_reach",
    "support_speed",
]
