"""gyro_sim_ros: vibrating-beam MEMS gyroscope emulator."""

__version__ = "0.1.0"
