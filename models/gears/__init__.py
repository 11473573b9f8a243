"""Gear geometry and mesh stiffness: kinematics, ISO 6336, potential energy, faults, backlash."""

__all__: list[str] = []
