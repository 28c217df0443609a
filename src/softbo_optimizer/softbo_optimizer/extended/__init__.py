"""The search over the extended motion space (docs/motion.md): (v, a) x motion family, with the
swing shaper's own numbers set by the camera's ringing estimate. Plain Python, no rclpy."""
