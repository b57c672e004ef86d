"""The simulated SCARA arm (after the ADEPT One of the paper) that reaches a chosen grasp.

- :mod:`app.arm.scara`: geometry, joint limits, forward kinematics and closed-form IK;
- :mod:`app.arm.urdf`: the arm and gripper as URDF (authored here; ``scara.urdf`` is the default);
- :mod:`app.arm.trajectory`: minimum-jerk, rest-to-rest joint trajectories;
- :mod:`app.arm.planner`: approach, descend, close, lift for one grasp, with checks and JSON;
- :mod:`app.arm.cli`: ``grasp-explorer plan-reach``.

Nothing here imports viser; :mod:`app.views.arm_view` draws and animates it.
"""
