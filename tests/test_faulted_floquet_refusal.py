"""Floquet on a gearbox with stiffness faults refuses Hill over the long period in one line
that names the field given: ``method`` or ``harmonics`` (with ``--method monodromy
--harmonics N`` it named the method the user had already chosen)."""

from __future__ import annotations

import pytest

from models import testbed
from models.description.gearbox import gearbox_from_dict, gearbox_to_dict
from validation.analyses import floquet_data


def _cracked():
    d = gearbox_to_dict(testbed())
    d["faults"] = [dict(gear="gear1", type="crack", tooth=0, depth=1e-3)]
    return gearbox_from_dict(d)


@pytest.mark.parametrize("method, harmonics, field", [
    ("hill", None, "method = 'hill'"),
    ("monodromy", 8, "harmonics = 8"),
    ("auto", 8, "harmonics = 8"),
])
def test_hill_over_the_long_period_is_refused_naming_the_field(method, harmonics, field):
    with pytest.raises(ValueError) as exc:
        floquet_data(_cracked(), method=method, harmonics=harmonics)
    msg = str(exc.value)
    assert msg.startswith(field) and "\n" not in msg
    assert "--method auto" in msg
