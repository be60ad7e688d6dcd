"""Facts shared by every AMOS package: names, timing and sensor layout (no rclpy here)."""
