"""shems-foxglove: the contract topics live in Foxglove (``node.py``: the ROS node; ``core.py``: no ROS, no SDK)."""
