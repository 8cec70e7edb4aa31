"""ROS 2's file formats without a ROS installation (:doc:`/guide/bags`, extra ``ros``): ballast's
plans out.

- :mod:`.description`: ``/robot_description``, the URDF (generated for particle robots);
- :mod:`.bag_writer`: ``ballast export``, a plan directory as a rosbag2 folder (MCAP or
  SQLite 3), and the ``FollowJointTrajectory`` goal as YAML.

Drives and tasks read from bags are the motion layer's (:mod:`ballast.motion.bag`).
Serialisation, storage and message definitions are rosbags'.
"""
