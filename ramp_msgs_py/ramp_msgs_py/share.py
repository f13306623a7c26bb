"""Where a package's installed data lives (share/<package>/...), for ROS and pip users alike."""
from __future__ import annotations

import os
import sys
from pathlib import Path


def share_dir(package: str, sub: str, source: Path) -> Path:
    """share/<package>/<sub>: found by ament_index (a sourced ROS environment or
    AMENT_PREFIX_PATH), else under this interpreter's prefix (a pip install), else ``source``
    (a source checkout)."""
    try:
        from ament_index_python.packages import get_package_share_directory
        installed = Path(get_package_share_directory(package)) / sub
        if installed.is_dir():
            return installed
    except (ImportError, LookupError, ValueError, OSError):
        pass
    for candidate in (Path(sys.prefix) / "share" / package / sub, Path(source)):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(
        f"share/{package}/{sub} is neither on AMENT_PREFIX_PATH "
        f"({os.environ.get('AMENT_PREFIX_PATH', 'unset')}) nor under {sys.prefix}")
