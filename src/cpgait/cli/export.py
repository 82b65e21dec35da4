"""``cpgait export``: turn a finished run into a file another tool plays.

    cpgait export --format ros2-trajectory runs/walk --out gait.yaml
    # gait.yaml: the trajectory_msgs/msg/JointTrajectory as YAML (ros2 topic pub ... "$(cat gait.yaml)")
    # gait.controllers.yaml: ros2_control parameters (joint_trajectory_controller for the URDF's joints)
    # gait_bag/: the same message in a ROS 2 bag (ros2 bag play gait_bag)

docs/ros2.md gives the steps on a ros2_control robot.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import CpgaitError
from .common import output_file

NAME = "export"
HELP = "export a finished run for another tool (a ROS 2 JointTrajectory with its ros2_control parameters)"

FORMATS = ("ros2-trajectory",)


def add_arguments(p) -> None:
    p.add_argument("run_dir", metavar="RUN_DIR", help="the --out folder of a cpgait walk")
    p.add_argument("--format", required=True, choices=FORMATS,
                   help="ros2-trajectory: trajectory_msgs/msg/JointTrajectory (YAML and a bag) and a ros2_control "
                        "parameter file")
    p.add_argument("--out", required=True, metavar="FILE.yaml",
                   help="the trajectory's YAML; FILE.controllers.yaml and FILE_bag/ are written beside it")
    p.add_argument("--lead-in-s", type=float, default=2.0, metavar="S",
                   help="time [s] before the first point, for the controller to reach the start pose; default 2")
    p.add_argument("--force", action="store_true", help="overwrite existing files")


def run(args) -> int:
    import shutil

    from ..ros.bag import require_rosbags
    from ..ros.trajectory import TOPIC, controllers_yaml, read_run, trajectory_yaml, write_trajectory_bag

    require_rosbags("cpgait export --format ros2-trajectory")
    out = output_file(args.out, args.force, ".yaml")
    stem = out.path.with_suffix("")
    controllers = output_file(str(stem) + ".controllers.yaml", args.force, ".yaml")
    bag = Path(str(stem) + "_bag")
    if bag.exists() and not args.force:
        raise CpgaitError(f"--out {args.out}: its bag {bag} exists already; --force replaces it")
    traj = read_run(args.run_dir, args.lead_in_s)
    with out as work, controllers as work_c:
        work.write_text(trajectory_yaml(traj))
        work_c.write_text(controllers_yaml(traj))
        if bag.exists():
            shutil.rmtree(bag)
        write_trajectory_bag(bag, traj)
    print(f"{len(traj.t_s)} points of {len(traj.names)} joints over {traj.t_s[-1]:.2f} s -> {out.path}, "
          f"{controllers.path}, {bag} (topic {TOPIC})")
    return 0
