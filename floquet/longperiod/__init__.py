"""Long periods: steady states, Floquet exponents and transient lines over a long common period."""

from floquet.longperiod.harmonic import (
    LongPeriodFloquet,
    LowRankResponse,
    Repetition,
    long_period_monodromy,
    lowrank_periodic_response,
    repeated_product,
    sub_interval_labels,
)

__all__ = [
    "LowRankResponse",
    "lowrank_periodic_response",
    "Repetition",
    "sub_interval_labels",
    "repeated_product",
    "LongPeriodFloquet",
    "long_period_monodromy",
]
