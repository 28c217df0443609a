"""A live campaign in plain Python: the loop, what a trial answered, the result, ids, the
result file and what a campaign bag holds. No rclpy."""
