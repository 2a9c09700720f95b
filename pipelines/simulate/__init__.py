"""The simulate stage: the robot's motion under loads applied at t = 0 (rodsim dynamics)."""
