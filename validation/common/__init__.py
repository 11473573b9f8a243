"""Shared plumbing: atomic file output, JSON conversion, request-size limits."""

__all__: list[str] = []
