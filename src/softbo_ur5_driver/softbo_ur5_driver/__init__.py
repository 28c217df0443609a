"""U-path geometry and exact trapezoidal timing, URScript generation, the driver node with its urscript (real UR5) and mujoco (simulated) backends, a fake UR controller and the plan dry-run tool."""
