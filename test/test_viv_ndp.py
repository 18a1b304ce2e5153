"""The NDP high-mode riser (Trim et al. 2005, J. Fluids Struct. 21, 335-361), three of the 22
tow speeds of the validation (docs/viv_validation.md, `make docs`), with the default VIV
model: the synchronisation model, `ulveseter2019`, no drag amplification, on
config/ndp_riser.yaml as config/ndp_validation.yaml runs it (30 s, the first 10 s skipped,
200 Hz samples).

Measured (docs/data/, CableDyn's digitisations of Trim et al. Fig. 16 and 18 and Thorsen et
al. 2016 Fig. 8a): CF and IL sigma/D (+-0.01-0.02), the fundamental CF strain and the CF
frequency (+-0.3 Hz). Spec per speed: sigma/D and strain within a factor exp(0.25) = 1.28 of
the measurement (the issue's targets are on the 22-speed means: 10 % on sigma/D, an r.m.s.
log error of 0.18 on the strain; one speed scatters more), f D/U within 15 % (the mean's
target is 5 %; at 2.0 m/s the model is 11 % high). Regression: each figure within 2 % of what
the validation run measured on the development machine (the response is chaotic over 30 s:
another BLAS can move it by a few per cent).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest

from riser_ros.analysis.viv_response import viv_response_of_run
from riser_ros.model import load_config
from riser_ros.model.runs.run import run_simulation

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "docs" / "data"
D = 0.027                                   # NDP riser's outer diameter [m]


def _rows(name: str) -> dict[float, dict]:
    with (DATA / name).open() as fh:
        rows = csv.DictReader(line for line in fh if not line.startswith("#"))
        return {float(r["speed_ms"]): r for r in rows}


MEASURED = _rows("ndp_riser_trim2005.csv")
FREQUENCIES = _rows("ndp_riser_trim2005_frequencies.csv")
#: speed [m/s] -> (CF sigma/D, IL sigma/D, CF strain [1e-4], CF f D/U or None) of the
#: validation run (docs/viv_validation.md, ulveseter2019, drag amplification none).
VALIDATION = {0.5: (0.428, 0.151, 0.334, None),
              1.0: (0.433, 0.147, 1.025, 0.152),
              2.0: (0.463, 0.169, 2.372, 0.149)}


@pytest.mark.parametrize("speed", sorted(VALIDATION))
def test_ndp_riser_response_at_a_tow_speed(speed):
    cfg = load_config(ROOT / "config" / "ndp_riser.yaml",
                      ["viv.enabled=true", f"current.speed={speed}", "analysis.transient=10.0"])
    assert (cfg.viv.model, cfg.viv.coefficients, cfg.viv.drag_amplification) == \
        ("synchronisation", "ulveseter2019", "none")
    result = run_simulation(cfg, 30.0, [], sample_rate=200.0, live_fatigue=False)
    r = viv_response_of_run(cfg, result)
    got = (r.crossflow_sigma_over_d, r.inline_sigma_over_d,
           r.crossflow_fundamental_strain / 1e-4)
    m = MEASURED[speed]
    meas = (float(m["cf_sigma_over_d"]), float(m["il_sigma_over_d"]), float(m["cf_strain_1e4"]))
    print(f"\n  U {speed} m/s: CF, IL sigma/D, strain [1e-4] {got} (measured {meas}); "
          f"CF f D/U {r.crossflow_strouhal:.4f}")
    for name, g, x, today in zip(("CF sigma/D", "IL sigma/D", "strain"), got, meas,
                                 VALIDATION[speed]):
        assert abs(math.log(g / x)) <= 0.25, (name, g, x)          # spec
        assert g == pytest.approx(today, rel=0.02), name           # regression
    if speed in FREQUENCIES:
        st = float(FREQUENCIES[speed]["cf_frequency_hz"]) * D / speed
        assert r.crossflow_strouhal == pytest.approx(st, rel=0.15)                  # spec
        assert r.crossflow_strouhal == pytest.approx(VALIDATION[speed][3], rel=0.02)
