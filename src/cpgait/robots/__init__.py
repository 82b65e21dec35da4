"""Robot descriptions: :class:`RobotSpec` and :class:`LegSpec`, the built-in robots, TOML files.

    >>> from cpgait.robots import get_robot
    >>> spec = get_robot("quadruped")          # or get_robot("path/to/robot.toml")
    >>> spec.leg_names, spec.neutral_feet_body().shape
    (('LF', 'RF', 'LH', 'RH'), (4, 3))
"""

from .lookup import get_robot
from .builtin import (LYNXMOTION_LEG, builtin_robot, example_robot_path, example_robots, list_robots,
                      make_robot)
from .spec import LegSpec, RobotSpec, ServoSpec, evenly_spaced_mounts
from .toml_io import load_robot_toml, robot_from_dict, robot_to_dict, robot_to_toml, save_robot_toml

__all__ = [
    "LYNXMOTION_LEG", "LegSpec", "RobotSpec", "ServoSpec", "builtin_robot", "evenly_spaced_mounts",
    "example_robot_path", "example_robots",
    "get_robot", "list_robots", "load_robot_toml", "make_robot", "robot_from_dict", "robot_to_dict",
    "robot_to_toml", "save_robot_toml",
]
