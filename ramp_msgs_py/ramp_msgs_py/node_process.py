"""The life of a node process, as the ros2/examples nodes live it: init, build (the node
validates its parameters in its constructor), start, spin, and a clean shutdown on Ctrl-C,
SIGTERM or an external shutdown.

rclpy's own signal handlers shut the context down at the signal, before the node could say
its last word (the planner's: stop the robot, so that it does not run on into a phase whose
gripper commands nobody will send). Here the first Ctrl-C or SIGTERM only ends the spin; the
node's ``stop()`` runs while it can still publish, then the context is shut down. A second
signal ends the process at once. (The handler raises nothing: an exception raised inside
rclpy's message take comes out of pybind11 as "Unable to convert call argument".)"""
from __future__ import annotations

import signal
import sys
import threading

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

SIGNAL_POLL_S = 0.1  # s: the longest a signal waits to be seen


def _on_signals(stopping: threading.Event, seen: list) -> None:
    def handler(signum, frame):
        seen.append(signal.Signals(signum).name)
        stopping.set()
        for sig in (signal.SIGINT, signal.SIGTERM):  # a second one ends the process
            signal.signal(sig, signal.SIG_DFL)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, handler)


def run_node(make, name: str, args=None) -> int:
    """Run the node ``make()`` builds; exit code 1 with a message on bad parameters, or when
    the node sets ``failure`` (its threads' fatal error: a supervisor must see it die).

    The node may have ``start()`` (called before spinning) and ``stop()`` (called before it
    is destroyed, the context still up), for the threads it owns and its last messages."""
    stopping, signals = threading.Event(), []
    _on_signals(stopping, signals)  # before init: a signal from the start on is an orderly stop
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = executor = None
    try:
        try:
            node = make()
        except (ValueError, ParameterException) as exc:
            print(f"{name}: bad parameters: {exc}", file=sys.stderr)
            return 1
        if stopping.is_set():  # asked to stop while it was being built
            return 0
        if hasattr(node, "start"):
            node.start()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        # a bounded wait: rclpy.spin waits in C until something wakes it (the sim_bridge has
        # no timer of its own), and the signal would not be seen
        while rclpy.ok() and not stopping.is_set() and not getattr(node, "failure", ""):
            executor.spin_once(timeout_sec=SIGNAL_POLL_S)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        # A shutdown of the context while the executor takes a message fails the take
        # ("Unable to convert call argument", as ros/joint_state_publisher #117 reports):
        # part of the shutdown, not an error. While the context is up, it is.
        if rclpy.ok():
            raise
    finally:
        try:
            if node is not None and rclpy.ok():
                failure = getattr(node, "failure", "")
                why = (f"on {signals[0]}" if signals else f"on its failure: {failure}"
                       if failure else "on an error" if sys.exc_info()[0]
                       else "the context was shut down")
                node.get_logger().info(f"stopping {why}")
            if node is not None and hasattr(node, "stop"):
                node.stop()
        finally:  # whatever stop() did, the node and the context go
            if executor is not None:
                executor.shutdown(timeout_sec=1.0)
            if node is not None:
                node.destroy_node()
            rclpy.try_shutdown()
    failure = getattr(node, "failure", "")
    if failure:
        print(f"{name}: {failure}", file=sys.stderr)
        return 1
    return 0
