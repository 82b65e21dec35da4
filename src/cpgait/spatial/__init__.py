"""The spatial subsystem: where each foot goes (docs/architecture.md).

* :mod:`cpgait.spatial.trajectories` - parametric foot paths (Model 3, shapes of section 3.1).
* :mod:`cpgait.spatial.ffnn` - the feed-forward network of Models 1 and 2 (pure math);
  :mod:`cpgait.spatial.training` - its targets and training methods (numba kernel in ``_ffnn_kernel``);
  :mod:`cpgait.spatial.ffnn_io` - its ``.npz`` weights files.
"""

SPATIAL_PARAMETRIC, SPATIAL_FFNN = 0, 1

#: Every spatial stage and the code the compiled step loop (:mod:`cpgait.pipeline.step`) runs it by.
SPATIAL_CODES = {"parametric": SPATIAL_PARAMETRIC, "ffnn": SPATIAL_FFNN}

#: Every spatial stage's ``"module:callable"`` that makes it from ``(cfg, robot)`` (imported on use).
SPATIAL_STAGES = {"parametric": "cpgait.spatial.parametric:ParametricSpatial.from_config",
                  "ffnn": "cpgait.spatial.neural:FFNNSpatial.from_config"}

from .ffnn import FFNN, INPUT_KINDS, OUTPUTS  # noqa: E402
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
    "FFNN",
    "INPUT_KINDS",
    "OUTPUTS",
    "SHAPES",
    "SUPPORT_END",
    "FootPath",
    "foot_offset",
    "foot_targets_body",
    "max_reach",
    "support_speed",
]
