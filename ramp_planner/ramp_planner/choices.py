"""A parameter's value checked against the Enum of its choices (a node's text parameter, a
scenario's key, a core function's argument)."""
from __future__ import annotations

from enum import Enum
from typing import TypeVar

E = TypeVar("E", bound=Enum)


def check_choice(choices: type[E], name: str, value) -> E:
    """``value`` as a member of ``choices``, else a ValueError naming ``name`` and them."""
    try:
        return choices(value)
    except ValueError:
        raise ValueError(f"{name} must be one of "
                         f"{', '.join(c.value for c in choices)}, got {value!r}") from None
