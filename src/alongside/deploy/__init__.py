"""A trained follower meets a real robot: ONNX export (:mod:`alongside.deploy.export`), the
transport-agnostic decision core (:mod:`alongside.deploy.core`), the ROS 1 node
(:mod:`alongside.deploy.ros_node`) and a bridge that runs the simulator as a ROS robot
(:mod:`alongside.deploy.ros_bridge`). Importing this package needs neither ROS nor onnxruntime:
the ROS modules import rospy when they run, the export module onnx when it exports.
"""

__all__: list[str] = []
