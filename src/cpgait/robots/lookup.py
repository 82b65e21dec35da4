"""Robots by name or file: the built-ins, the shipped examples and the user's own TOML files."""

from __future__ import annotations

from ..errors import CpgaitError
from .builtin import builtin_robot, example_robot_path, example_robots, list_robots
from .spec import RobotSpec
from .toml_io import load_robot_toml


def get_robot(name_or_path) -> RobotSpec:
    """A robot by built-in name (``quadruped``, ``hexapod``), by shipped example name (``octopod``),
    or loaded from a ``.toml`` file path."""
    if isinstance(name_or_path, RobotSpec):
        return name_or_path
    text = str(name_or_path)
    if text in list_robots():
        return builtin_robot(text)
    if text.lower().endswith(".toml"):
        return load_robot_toml(text)
    if text in example_robots():
        return load_robot_toml(example_robot_path(text))
    known = list(list_robots()) + [n for n in example_robots() if n not in list_robots()]
    raise CpgaitError(f"unknown robot {text!r}; known: {', '.join(known)}, or a path to a .toml file")
