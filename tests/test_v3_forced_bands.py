"""V3's forced-line amplitude check on derived bands, at its default (Timoshenko shafts
pinned on the prediction, 32-element beam reference).

The bands are the estimator's plus the model's: the first-order change of the resonances'
response near the line between the AMM and the beam model, and the prediction's own change
of the line when the shafts' torsion is distributed as in the beam (the AMM lumps it:
stage-2 mesh line 547.2 Hz -0.36 / -0.16 / -0.16 dB per sensor, the converged beam -0.4 /
-0.2 / -0.2).  The pass is tests/test_validation.py (measured 0.64 of the band at most).
Negative control: a prediction with the stage-2 mesh's stiffness variation 10 % larger
(its parametric excitation, +0.8 dB on its first harmonic) fails the check at 547.2 Hz in
every sensor (measured -1.3 / -1.1 / -1.1 dB against bands 0.6 / 0.3 / 0.4).
"""

import pytest

pytest.importorskip("exudyn")

from models.description.gearbox import with_value  # noqa: E402
from models.testbed import testbed  # noqa: E402
from validation.suite.cases import get_case  # noqa: E402


@pytest.mark.slow
def test_v3_forced_bands_fail_with_a_larger_stage2_variation():
    gb = testbed()
    wrong = with_value(gb, "meshes[1].stiffness.variation",
                       1.1 * gb.meshes[1].stiffness.variation)
    r = get_case("V3").run(gb, quick=True, prediction_gearbox=wrong)
    c = next(c for c in r.checks if c.name == "forced_line_amplitudes")
    assert not c.passed
    outside = [s for s in c.values["outside"] if s.startswith("547.2 Hz")]
    assert len(outside) == 3, c.values["outside"]
