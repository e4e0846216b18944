# Parameters for the gyro_node ROS 2 node.
# Placeholder: the node issue fills in the full parameter set.
gyro_node:
  ros__parameters:
    preset: table3
