"""The real UR5: URScript programs, the controller's robot-state stream, the callback link."""
