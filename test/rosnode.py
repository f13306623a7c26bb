"""A test node in a DDS context of its own, spun by the test while it waits."""
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor


class TestNode:
    """A node with the subscriptions the test gives it; ``wait_for`` spins it."""

    __test__ = False  # not a test class for pytest

    def __init__(self, name: str):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def wait_for(self, condition, what, timeout=240.0, procs=None):
        """Spin until condition() holds; fail at the timeout or when a process exited."""
        deadline = time.monotonic() + timeout
        while not condition():
            if procs is not None and procs.exited():
                raise AssertionError(f"{procs.exited()} exited while waiting for {what}")
            assert time.monotonic() < deadline, f"timed out waiting for {what}"
            self.executor.spin_once(timeout_sec=0.05)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
