"""Kinematic 3R simulator serving FollowJointTrajectory, bringup, MCAP recorder and renderer."""
