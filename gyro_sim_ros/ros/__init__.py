"""ROS 2 interface of gyro_sim_ros (the only subpackage that imports rclpy or messages)."""
