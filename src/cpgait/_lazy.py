"""Registry entries that name what they make as ``"module:callable"`` text, imported when first
needed (so a registry can list a backend or a stage without importing ``mujoco`` or a network)."""

from __future__ import annotations

import importlib


def named(path: str):
    """The object ``path`` names, ``"package.module:Class.attribute"``."""
    module, _, name = path.partition(":")
    obj = importlib.import_module(module)
    for part in name.split("."):
        obj = getattr(obj, part)
    return obj
