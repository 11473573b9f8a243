"""Shared plumbing: atomic file output, JSON conversion, request-size limits, description paths."""

__all__: list[str] = []
