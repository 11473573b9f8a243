"""Exudyn builders: shafts (beam, modal, ANCF), mesh user functions, sensors, outputs."""

__all__: list[str] = []
