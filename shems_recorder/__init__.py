"""Recorder: ROS topics -> MCAP through the log writer of shems_msgs_py."""
