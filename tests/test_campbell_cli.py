"""``gearbox-floquet campbell``: speeds in rpm, Hill sweep against the monodromy."""

import json

import numpy as np
import pytest

from validation.cli.campbell import parse_speeds
from validation.cli.main import main


def test_campbell_matches_monodromy_at_a_speed(tmp_path, capsys):
    """The sweep's basis frequencies at 1710 rpm against the monodromy's (exact in
    harmonics, an independent route) of the same reduced system: 1e-3 (Hill truncation
    H=12, checked by the command itself against H+4)."""
    from floquet import analyze
    from floquet.reduction import reduce_modal
    from models import testbed
    from validation.analyses import FLOQUET_CUTOFF_HZ, periodic_system

    out = tmp_path / "c"
    assert main(["campbell", "--speeds", "900,1710", "--json", "--out", str(out)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert (out / "campbell.png").stat().st_size > 10000
    assert json.loads((out / "campbell.json").read_text())["speeds_rpm"] == [900.0, 1710.0]
    assert data["success"] and data["truncation_change"] <= 1e-3
    gb = testbed()
    system = reduce_modal(periodic_system(gb), FLOQUET_CUTOFF_HZ).system
    ref = analyze(system, tol=1e-8, fallback=False)
    f_ref = np.sort(np.abs(np.asarray(ref.frequencies_hz)))[::2][:10]
    f = np.asarray(data["frequencies_hz"][1][:10])
    assert np.allclose(f, f_ref, rtol=1e-3)
    orders = np.asarray(data["mesh_orders"])
    # mesh order = teeth of each stage's driving gear x its shaft's order (1, then 32/80)
    assert np.allclose(orders, [32, 48 * 32 / 80])
    # stage 1 at 1x crosses each basis frequency between 900 rpm (480 Hz) and 1710 rpm
    # (912 Hz) once, at rpm = 60 f_k / 32 (f_k nearly constant over speed)
    c1 = [c for c in data["crossings"] if c["mesh"] == "stage1" and c["harmonic"] == 1]
    fk = f_ref[(f_ref > 480) & (f_ref < 912)]
    assert len(c1) == fk.size > 0
    assert np.allclose([c["speed_rpm"] for c in c1], 60 * fk / 32, rtol=1e-3)


@pytest.mark.parametrize("text", ["3000:500:5", "500:3000:1", "a:b:c", "0,100", "1e9"])
def test_bad_speeds_exit_2(capsys, text):
    assert main(["campbell", "--speeds", text]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--speeds" in err


def test_parse_speeds():
    assert np.allclose(parse_speeds("500:3000:6"), [500, 1000, 1500, 2000, 2500, 3000])
    assert np.allclose(parse_speeds("2000,1000"), [1000, 2000])
