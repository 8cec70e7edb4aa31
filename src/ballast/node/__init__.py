"""The online stabiliser on a ROS 2 graph (:doc:`/guide/node`; extra ``ros2``).

- :mod:`.stabiliser_node`: ``ballast node``, the stabiliser in the robot's loop;
- :mod:`.sim_robot`: ``ballast sim-robot``, MuJoCo publishing what a robot would;
- :mod:`.inputs`: the topics read and checked (they are untrusted);
- :mod:`.wire`: the large messages (a drive ahead, a trajectory) read and written as bytes;
- :mod:`.outgoing`: the diagnostics and markers;
- :mod:`.ros2`: rclpy, loaded on first use, discovery on this machine by default.

Nothing here is imported by ``import ballast``.
"""
