"""The `optimize` node (rclpy): parameters, the session, signals, the RunTrial client, the
recorder, the recording gate and the console."""
