"""The bag format: rosbag2 MCAP writing, reading, scanning and recovery, CDR and message
definitions (no rclpy). Imports the core only.
"""
