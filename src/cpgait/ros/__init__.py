"""cpgait for ROS 2 tools, without a ROS installation: walks as ROS 2 bags (:mod:`.bag`), finished runs
as ``trajectory_msgs/msg/JointTrajectory`` with a ``ros2_control`` parameter file (:mod:`.trajectory`),
and the robot's URDF joints and frames (:mod:`.frames`). The bag writers need the ``ros`` extra
(``pip install 'cpgait[ros]'``: ``rosbags``); :mod:`.frames` needs only the core. docs/ros2.md.
"""
