"""Batch simulator (no ROS): the plant core and a damping law in one process, logging to MCAP."""
