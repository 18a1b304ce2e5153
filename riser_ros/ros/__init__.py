"""The ROS 2 layer: everything that imports rclpy or ROS message packages.

The node (:mod:`.node`) translates messages and time and owns a Simulator and a run recorder;
it holds no physics. :mod:`.scenario` publishes a schedule of inputs, :mod:`.player` plays a
recording onto topics, :mod:`.demo` runs node and scenario with a live status line.
:mod:`.startup` (the console scripts' entry) and :mod:`.shutdown` make the executables end
cleanly on SIGINT and SIGTERM at any moment.
"""
