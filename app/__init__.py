"""grasp-explorer: a browser explorer of two-finger grasp C-space (viser front end over graspcore)."""
