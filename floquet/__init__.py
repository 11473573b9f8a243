"""floquet."""
