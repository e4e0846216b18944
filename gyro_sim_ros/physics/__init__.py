"""Pure physics core of the beam gyroscope (no rclpy): parameters, modes, equations, solvers."""
