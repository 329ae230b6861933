"""The message contract of shems: topic names, QoS, typed samples, CDR codecs and the MCAP log format.

Pure Python (no rclpy): the batch simulator and the ROS nodes share these bytes.
"""
