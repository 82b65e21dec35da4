"""The ROS 2 message types cpgait writes, as a small ``rosbags`` type store.

rosbags' store of a whole distribution defines some thousand message classes on first use (0.1-0.2 s,
most of what a bag of a short walk costs); cpgait writes :data:`TYPES` and their fields alone. Their
definitions, as rosbags generates them from its ROS 2 Jazzy store (the text rosbag2 records in a
bag), are in ``cpgait/data/ros2_jazzy_msgs.json``; ``tests/test_rosbag.py`` checks that they are
still rosbags' own, text and RIHS01 hash. After a change to :data:`TYPES`:

    python -m cpgait.ros.messages     # rewrites cpgait/data/ros2_jazzy_msgs.json from rosbags
"""

from __future__ import annotations

import functools
import json
from pathlib import Path

#: The ROS 2 distribution the definitions are taken from.
DISTRO = "ros2_jazzy"
#: The message types of cpgait's bags (their field types come with them).
TYPES = ("std_msgs/msg/String", "rosgraph_msgs/msg/Clock", "sensor_msgs/msg/JointState", "tf2_msgs/msg/TFMessage",
         "visualization_msgs/msg/MarkerArray", "geometry_msgs/msg/WrenchStamped", "std_msgs/msg/Float64",
         "std_msgs/msg/Float64MultiArray", "trajectory_msgs/msg/JointTrajectory")
#: Where the definitions are kept.
DEFINITIONS = Path(__file__).resolve().parent.parent / "data" / f"{DISTRO}_msgs.json"
#: The line between the definitions of a message and of each type it uses (rosbag2's format).
_SEPARATOR = "=" * 80 + "\n"


def definitions_from_rosbags() -> dict[str, str]:
    """``{type: definition}`` of :data:`TYPES` as rosbags generates them from its :data:`DISTRO` store."""
    from rosbags.typesys import Stores, get_typestore

    full = get_typestore(Stores(DISTRO))
    return {name: full.generate_msgdef(name, ros_version=2)[0] for name in TYPES}


def _parsed(name: str, text: str) -> dict:
    from rosbags.typesys import get_types_from_msg

    blocks = text.split(_SEPARATOR)
    types = dict(get_types_from_msg(blocks[0], name))
    for block in blocks[1:]:
        head, _, body = block.partition("\n")
        package, _, typ = head.removeprefix("MSG: ").partition("/")
        types.update(get_types_from_msg(body, f"{package}/msg/{typ}"))
    return types


@functools.lru_cache(maxsize=1)
def typestore():
    """A rosbags type store of :data:`TYPES` alone, its definitions looked up once per type (its
    serializers look up every nested type's definition on every message otherwise)."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.EMPTY)
    types: dict = {}
    for name, text in json.loads(DEFINITIONS.read_text()).items():
        types.update(_parsed(name, text))
    store.register(types)
    store.get_msgdef = functools.lru_cache(maxsize=None)(store.get_msgdef)
    return store


if __name__ == "__main__":
    DEFINITIONS.write_text(json.dumps(definitions_from_rosbags(), indent=1) + "\n")
    print(f"{len(TYPES)} message types -> {DEFINITIONS}")
