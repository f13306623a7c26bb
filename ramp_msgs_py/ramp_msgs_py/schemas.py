"""ros2msg schema texts for MCAP, built from the installed message definitions.

MCAP's ``ros2msg`` encoding (as rosbag2 writes it): the type's own ``.msg`` text, then each type
it depends on, once, after a line of 80 ``=`` and ``MSG: pkg/msg/Type``. The ``.msg`` files are
the ones the message packages install to ``share/<pkg>/msg/``, found through ament_index, so
the schema always matches the message code in use.
"""
from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path

PRIMITIVES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring"})
SEPARATOR = "=" * 80


def _split_type(msg_type: str) -> tuple[str, str]:
    parts = msg_type.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise ValueError(f"not a message type name: {msg_type!r} (expected pkg/msg/Type)")


# The .msg texts of types this stack writes without their package installed (the PyPI ROS
# wheels have no tf2_msgs): tf2_msgs/msg/TFMessage.msg of ros2/geometry2, verbatim. Their
# dependencies come from the installed packages as usual.
KNOWN_TEXTS = {"tf2_msgs/msg/TFMessage": "geometry_msgs/TransformStamped[] transforms\n"}


def _msg_text(msg_type: str) -> str:
    """The .msg text of ``pkg/msg/Type``: the installed file, else KNOWN_TEXTS' copy."""
    pkg, name = _split_type(msg_type)
    try:
        return msg_file(msg_type).read_text()
    except ValueError:
        known = KNOWN_TEXTS.get(f"{pkg}/msg/{name}")
        if known is None:
            raise
        return known


def msg_file(msg_type: str) -> Path:
    """The installed .msg file of ``pkg/msg/Type``."""
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
    pkg, name = _split_type(msg_type)
    try:
        path = Path(get_package_share_directory(pkg)) / "msg" / f"{name}.msg"
    except PackageNotFoundError as exc:
        raise ValueError(f"message package {pkg!r} of {msg_type!r} is not installed") from exc
    if not path.is_file():
        raise ValueError(f"{msg_type!r}: {path} does not exist")
    return path


def field_types(text: str, package: str) -> list[str]:
    """The message types (``pkg/msg/Type``) of the fields of a .msg text, in order."""
    out = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        base = re.split(r"[\[<]", line.split()[0], maxsplit=1)[0]
        if base in PRIMITIVES:
            continue
        pkg, name = (base.split("/")[0], base.split("/")[-1]) if "/" in base else (package, base)
        out.append(f"{pkg}/msg/{name}")
    return out


@lru_cache(maxsize=None)
def message_definition(msg_type: str) -> str:
    """The full ros2msg schema text of ``pkg/msg/Type`` (e.g. sensor_msgs/msg/JointState)."""
    pkg, name = _split_type(msg_type)
    root = _msg_text(msg_type)
    seen, order = {f"{pkg}/msg/{name}"}, []

    def visit(text: str, package: str) -> None:
        for dep in field_types(text, package):
            if dep not in seen:
                seen.add(dep)
                dep_text = _msg_text(dep)
                order.append((dep, dep_text))
                visit(dep_text, dep.split("/")[0])

    visit(root, pkg)
    parts = [root.rstrip("\n")]
    parts += [f"{SEPARATOR}\nMSG: {dep}\n{text.rstrip(chr(10))}" for dep, text in order]
    return "\n".join(parts) + "\n"
