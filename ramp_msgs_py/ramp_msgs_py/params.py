"""Parameter declarations with descriptors and ranges, shared by the nodes."""
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor


def float_param(name: str, default: float, lo: float, hi: float, text: str,
                read_only: bool = False):
    """(name, default, descriptor) of a floating-point parameter in [lo, hi]; a read-only
    one is set at start-up (command line, parameter file) and refused afterwards."""
    return name, float(default), ParameterDescriptor(
        description=text, read_only=read_only,
        floating_point_range=[FloatingPointRange(from_value=lo, to_value=hi)])


def int_param(name: str, default: int, lo: int, hi: int, text: str, read_only: bool = False):
    return name, int(default), ParameterDescriptor(
        description=text, read_only=read_only,
        integer_range=[IntegerRange(from_value=lo, to_value=hi)])


def text_param(name: str, default: str, text: str, read_only: bool = True):
    return name, default, ParameterDescriptor(description=text, read_only=read_only)
