"""Message classes and decoding for the bag tools: a damaged bag is read around its damage,
with a count of what was skipped, never a traceback."""
from __future__ import annotations

import importlib
from collections import Counter

from rclpy.serialization import deserialize_message


def message_class(type_name: str):
    """The Python class of ``pkg/msg/Type``; ValueError for a name that is none (a type this
    install lacks, or a damaged schema record)."""
    try:
        pkg, kind, name = type_name.split("/")
        return getattr(importlib.import_module(f"{pkg}.{kind}"), name)
    except (ValueError, ImportError, AttributeError) as exc:
        raise ValueError(f"unknown message type {type_name!r}") from exc


class Decoder:
    """Deserializes messages; one that does not decode is skipped (None) and counted."""

    def __init__(self):
        self.failed: Counter[str] = Counter()

    def __call__(self, topic: str, data: bytes, cls):
        try:
            return deserialize_message(data, cls)
        except Exception:  # noqa: BLE001 - rclpy raises RMWError, or worse, on bad CDR
            self.failed[topic] += 1
            return None

    def errors(self) -> list[str]:
        return [f"{topic}: {n} message(s) that do not decode as the topic's type, skipped"
                for topic, n in sorted(self.failed.items())]
