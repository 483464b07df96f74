//! poe-ik: inverse kinematics and trajectory generation. Not implemented yet (see the IK issue).
