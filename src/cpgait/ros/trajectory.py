"""A finished run as a ROS 2 ``trajectory_msgs/msg/JointTrajectory``, for ``ros2_control``'s
``joint_trajectory_controller`` (``cpgait export --format ros2-trajectory RUN_DIR --out FILE``).

The trajectory holds every control step of the run's joint references (``q_<leg>_<joint>`` of
``trace.csv``, the gait the CPG commanded, in the URDF's convention: :mod:`cpgait.ros.frames`), with
velocities by central differences (:func:`numpy.gradient` over the run's time), each point at
``lead_in_s`` + its time since the first row: the controller moves the robot from wherever it stands
to the first point over the lead-in, then plays the gait at the run's own timing. It is written as
YAML (what ``ros2 topic pub`` takes), as a one-message bag (MCAP) on the controller's topic, and
with a ``ros2_control`` parameter file that declares the controller for the URDF's joints.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import CpgaitError
from ..legs import JOINTS
from .frames import urdf_joints

#: The controller's name in the parameter file and in its command topic.
CONTROLLER = "joint_trajectory_controller"
#: The topic the controller takes trajectories on.
TOPIC = f"/{CONTROLLER}/joint_trajectory"
#: The longest lead-in [s] accepted (a trajectory that waits longer than this before it starts is a typo).
MAX_LEAD_IN_S = 60.0


@dataclass(frozen=True)
class JointTrajectory:
    """``names`` (3N,) URDF joint names; ``t_s`` (T,) [s] each point's time from the trajectory's
    start (lead-in included); ``positions``, ``velocities`` (T, 3N) [rad, rad/s]; ``control_hz`` of the run."""

    names: tuple
    t_s: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    control_hz: float


def read_run(run_dir, lead_in_s: float = 2.0) -> JointTrajectory:
    """The :class:`JointTrajectory` of a ``cpgait walk --out RUN_DIR`` folder (its ``metrics.json``
    and ``trace.csv``)."""
    from ..io import read_csv
    from ..robots import get_robot

    lead = float(lead_in_s)
    if not np.isfinite(lead) or not 0.0 <= lead <= MAX_LEAD_IN_S:
        raise CpgaitError(f"--lead-in-s {lead_in_s!r}: out of range; must be in [0, {MAX_LEAD_IN_S:g}] s")
    run = Path(run_dir)
    for name in ("metrics.json", "trace.csv"):
        if not (run / name).is_file():
            raise CpgaitError(f"RUN_DIR {run}: no {name}; give the --out folder of a cpgait walk")
    try:
        config = json.loads((run / "metrics.json").read_text())["config"]
        robot_name, control_hz = config["robot"]["robot"], float(config["run"]["control_hz"])
    except (ValueError, KeyError, TypeError) as exc:
        raise CpgaitError(f"RUN_DIR {run}: metrics.json has no run configuration ({exc}); give the --out folder "
                          f"of a cpgait walk") from None
    robot = get_robot(robot_name)
    trace = read_csv(run / "trace.csv")
    missing = [f"q_{leg}_{j}" for leg in robot.leg_names for j in JOINTS if f"q_{leg}_{j}" not in trace]
    if missing:
        raise CpgaitError(f"RUN_DIR {run}: trace.csv has no column {missing[0]} for robot {robot.name!r}")
    t = np.asarray(trace["t"], dtype=float)
    if len(t) < 2:
        raise CpgaitError(f"RUN_DIR {run}: trace.csv has {len(t)} row; a trajectory needs at least 2")
    joints = urdf_joints(robot)
    q = np.stack([[trace[f"q_{leg}_{j}"] for j in JOINTS] for leg in robot.leg_names]).transpose(2, 0, 1)
    positions = np.ascontiguousarray(joints.to_urdf(q))
    velocities = np.ascontiguousarray(np.gradient(positions, t, axis=0))
    return JointTrajectory(joints.names, t - t[0] + lead, positions, velocities, control_hz)


def _duration(t_s: float) -> tuple[int, int]:
    ns = int(round(t_s * 1e9))
    return ns // 1_000_000_000, ns % 1_000_000_000


def _quoted(name: str) -> str:
    """A YAML single-quoted scalar (a joint name may hold any character)."""
    return "'" + str(name).replace("'", "''") + "'"


def _numbers(values) -> str:
    return "[" + ", ".join(f"{v:.12g}" for v in values) + "]"


def trajectory_yaml(traj: JointTrajectory) -> str:
    """The message as YAML (``ros2 topic pub TOPIC trajectory_msgs/msg/JointTrajectory "$(cat FILE)"``)."""
    lines = ["header:", "  stamp: {sec: 0, nanosec: 0}", "  frame_id: ''",
             "joint_names: [" + ", ".join(_quoted(n) for n in traj.names) + "]", "points:"]
    for t, q, v in zip(traj.t_s, traj.positions, traj.velocities):
        sec, ns = _duration(t)
        lines += [f"- positions: {_numbers(q)}", f"  velocities: {_numbers(v)}", "  accelerations: []",
                  "  effort: []", f"  time_from_start: {{sec: {sec}, nanosec: {ns}}}"]
    return "\n".join(lines) + "\n"


def controllers_yaml(traj: JointTrajectory) -> str:
    """A ``ros2_control`` parameter file: the controller manager with a ``joint_state_broadcaster``
    and a ``joint_trajectory_controller`` (position commands, position and velocity states, splines)
    for the trajectory's joints."""
    rate = max(100, int(round(traj.control_hz)))
    joints = "\n".join(f"      - {_quoted(n)}" for n in traj.names)
    return f"""# ros2_control parameters for the trajectory cpgait exported (docs/ros2.md)
controller_manager:
  ros__parameters:
    update_rate: {rate}  # [Hz]; the walk ran at {traj.control_hz:g} Hz
    joint_state_broadcaster:
      type: joint_state_broadcaster/JointStateBroadcaster
    {CONTROLLER}:
      type: joint_trajectory_controller/JointTrajectoryController

{CONTROLLER}:
  ros__parameters:
    joints:
{joints}
    command_interfaces:
      - position
    state_interfaces:
      - position
      - velocity
    interpolation_method: splines
    allow_partial_joints_goal: false
    state_publish_rate: 50.0
    constraints:
      stopped_velocity_tolerance: 0.01
      goal_time: 0.5
"""


def write_trajectory_bag(path, traj: JointTrajectory) -> Path:
    """A new bag folder ``path`` with the trajectory as one message on :data:`TOPIC` at time 0."""
    from .bag import BagWriter, require_rosbags

    require_rosbags("cpgait export --format ros2-trajectory")
    bag = BagWriter(path)
    try:
        T = bag.T
        Duration, Point = T["builtin_interfaces/msg/Duration"], T["trajectory_msgs/msg/JointTrajectoryPoint"]
        empty = np.zeros(0)
        points = [Point(positions=np.asarray(q, dtype=float), velocities=np.asarray(v, dtype=float), accelerations=empty,
                        effort=empty, time_from_start=Duration(*_duration(t)))
                  for t, q, v in zip(traj.t_s, traj.positions, traj.velocities)]
        header = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id="")
        message = T["trajectory_msgs/msg/JointTrajectory"](header=header, joint_names=list(traj.names), points=points)
        bag.add(TOPIC, "trajectory_msgs/msg/JointTrajectory")
        bag.write(TOPIC, 0, message)
    except BaseException:
        bag.abort()
        raise
    return bag.close()
