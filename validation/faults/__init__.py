"""Faulted gearboxes over the long period: steady state, Floquet exponents, references,
indicators."""

__all__: list[str] = []
