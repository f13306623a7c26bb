"""The life of a node process, as the ros2/examples nodes live it: init, build (the node
validates its parameters in its constructor), start, spin, and a clean shutdown on Ctrl-C,
SIGTERM or an external shutdown."""
from __future__ import annotations

import sys

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException


def run_node(make, name: str, args=None) -> int:
    """Run the node ``make()`` builds; exit code 1 with a message on bad parameters.

    The node may have ``start()`` (called before spinning) and ``stop()`` (called before it
    is destroyed), for the threads it owns."""
    rclpy.init(args=args)
    node = None
    try:
        try:
            node = make()
        except (ValueError, ParameterException) as exc:
            print(f"{name}: bad parameters: {exc}", file=sys.stderr)
            return 1
        if hasattr(node, "start"):
            node.start()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        # Under load a SIGINT can shut the context down while the executor takes a message,
        # and the take fails ("Unable to convert call argument", as ros/joint_state_publisher
        # #117 reports): part of the shutdown, not an error. While the context is up, it is.
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            if hasattr(node, "stop"):
                node.stop()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
