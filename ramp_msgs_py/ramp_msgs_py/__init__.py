"""RAMP interfaces: topic names, QoS, enums and message conversions (see DESIGN.md)."""
