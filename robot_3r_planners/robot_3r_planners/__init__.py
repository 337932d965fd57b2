"""Planning core (RRT, RRT*, Informed RRT*, PRM, A*), the 3R collision checker and the planner, obstacle and geometry nodes."""
