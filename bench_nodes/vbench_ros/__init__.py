"""The rclpy plumbing every node shares: the contract's QoS and message classes as rclpy
objects, and the nodes' main loop. Imports the core only."""
