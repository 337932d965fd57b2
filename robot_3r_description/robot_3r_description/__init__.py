"""URDF, scene files, joint limits and RViz configs of the 3R arm; Python loader, batched forward kinematics and safe angle-expression parsing."""
