"""cpgait: Central Pattern Generator gaits for legged robots.

The package follows the chapter's split of walking into a temporal subsystem (when each leg
moves: :mod:`cpgait.temporal`, :mod:`cpgait.gaits`, :mod:`cpgait.companding`) and a spatial
subsystem (where each foot goes: :mod:`cpgait.spatial`, :mod:`cpgait.kinematics`).
"""

__version__ = "0.1.0"
