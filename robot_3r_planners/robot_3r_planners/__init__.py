"""Planning core (RRT, RRT*, Informed RRT*, PRM, A*), the arm planning problem on the 3R collision checker, the planner nodes and the benchmark."""
