"""RAMP bringup: scenarios, recording, replay and reports."""
