"""Emulated RAMP robots: free-floating dynamics, compliant grippers, joint control."""
