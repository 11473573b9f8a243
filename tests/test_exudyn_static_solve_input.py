"""simulate_exudyn(static_solve=True) refines the static start; without static_start there
is nothing to refine, and the option was silently ignored: one clear ValueError, raised
before anything is built."""

import pytest

pytest.importorskip("exudyn")

from models.exudyn.build import simulate_exudyn  # noqa: E402
from models.testbed import testbed  # noqa: E402


def test_static_solve_without_static_start_is_refused():
    with pytest.raises(ValueError, match="static_solve = True: needs static_start = True"):
        simulate_exudyn(testbed(), "beam", duration=1e-3, static_start=False,
                        static_solve=True)
