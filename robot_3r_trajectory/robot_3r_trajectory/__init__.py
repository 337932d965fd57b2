"""Cubic and quintic polynomial segments, via-point trajectories and the via_point_trajectory node."""
