"""Small command-line tools of robot_3r_planners (robot_3r_param)."""
