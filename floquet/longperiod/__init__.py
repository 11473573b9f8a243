"""Long periods: steady states, Floquet exponents and transient lines over a long common period.

The public API of the five long-period modules:

* :mod:`floquet.longperiod.harmonic`: low-rank harmonic balance, repeated sub-intervals and
  the long-period monodromy (the names of the former module ``floquet.longperiod``);
* :mod:`floquet.longperiod.modal`: transient (free-response) lines over a long period;
* :mod:`floquet.longperiod.localfault`: a periodic system with a local, piecewise-linear
  stiffness change (:class:`LocallyPerturbedSystem`) and its Floquet exponents;
* :mod:`floquet.longperiod.localforced`: its periodic steady state under a load;
* :mod:`floquet.longperiod.localmodal`: its transient lines.
"""

from floquet.longperiod.harmonic import (
    LongPeriodFloquet,
    LowRankResponse,
    Repetition,
    long_period_monodromy,
    lowrank_periodic_response,
    repeated_product,
    sub_interval_labels,
)
from floquet.longperiod.localfault import (
    LocallyPerturbedSystem,
    deflated,
    local_fault_monodromy,
    smallest_divisor_at_least,
)
from floquet.longperiod.localforced import LocalPeriodicResponse, local_periodic_response
from floquet.longperiod.localmodal import local_fault_transient
from floquet.longperiod.modal import (
    LongPeriodTransient,
    long_period_transient,
    output_samples,
    real_modal_form,
    sampled_lines,
    transient_result,
)

__all__ = [
    # harmonic
    "LowRankResponse",
    "lowrank_periodic_response",
    "Repetition",
    "sub_interval_labels",
    "repeated_product",
    "LongPeriodFloquet",
    "long_period_monodromy",
    # modal
    "LongPeriodTransient",
    "long_period_transient",
    "output_samples",
    "real_modal_form",
    "sampled_lines",
    "transient_result",
    # localfault
    "LocallyPerturbedSystem",
    "deflated",
    "local_fault_monodromy",
    "smallest_divisor_at_least",
    # localforced
    "LocalPeriodicResponse",
    "local_periodic_response",
    # localmodal
    "local_fault_transient",
]
