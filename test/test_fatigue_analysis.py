"""Fatigue of a recording (riser_ros.analysis.fatigue, `riser analyze`'s fatigue section and
`riser fatigue`) against the closed form of a constant-amplitude sine.

A recording holds a bending moment M_x = M sin(2 pi f t) at one node, constant wall tension and
zero moments elsewhere. At the hot spot facing the moment the stress range is
S = 2 M D_s / (2 I) SCF, and N full cycles per f give the damage rate f S^m / a on the S-N
segment S falls in. The S-N constants below are DNV-RP-C203 (2016) Table 2-1 (air) and
Table 2-2 (seawater with cathodic protection), typed from the code, not from the package's
table. The analysed window holds 50 periods from an up-crossing to an up-crossing: ASTM
E1049-85 counts 49.5 cycles of range S and two half cycles of S/2 (from and to the zero ends),
so f S^m / a holds within the brief's 1 % (end effects: 0.75 % to 0.94 % here), and that exact
count holds to rounding (regression bound 1e-9).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from riser_ros.analysis.dataset import load_dataset
from riser_ros.analysis.fatigue import fatigue_of
from riser_ros.cli import main
from riser_ros.model.config import Config
from riser_ros.recording.run_recorder import RunArrays, record_arrays

YEAR_S = 365.25 * 24 * 3600.0
#: (log_a1, m1, log_a2, m2, n_switch) of DNV-RP-C203 (2016), stress in MPa.
F1_SEAWATER_CP = (11.299, 3.0, 14.832, 5.0, 1e6)
D_AIR = (12.164, 3.0, 15.606, 5.0, 1e7)

F_HZ = 0.5          # moment frequency [Hz]
FS = 50.0           # sample rate [Hz]
TRANSIENT = 5.0     # [s]
NODE = 4            # the loaded node
D_S = 0.025         # structural outer diameter [m] (riser.outer_diameter 0.028 includes a cover)
WALL_T = 800.0      # constant wall tension [N]


def _cycles_to_failure(s_mpa: float, curve: tuple) -> float:
    """N = a / S^m on the segment S [MPa] falls in."""
    log_a1, m1, log_a2, m2, n_switch = curve
    upper = log_a1 - m1 * math.log10(s_mpa) <= math.log10(n_switch)
    log_a, m = (log_a1, m1) if upper else (log_a2, m2)
    return 10.0**log_a / s_mpa**m


def _closed_form_rate(s_mpa: float, curve: tuple) -> float:
    """f S^m / a [1/year] on the segment S [MPa] falls in."""
    return F_HZ / _cycles_to_failure(s_mpa, curve) * YEAR_S


def _counted_rate(s_mpa: float, curve: tuple) -> float:
    """The ASTM count of the 100 s window [1/year]: 49.5 cycles of S, two halves of S/2."""
    damage = 49.5 / _cycles_to_failure(s_mpa, curve) + 1.0 / _cycles_to_failure(
        0.5 * s_mpa, curve)
    return damage / 100.0 * YEAR_S


def _config() -> Config:
    return Config().replace(**{"solver.n_elements": 10, "analysis.transient": TRANSIENT,
                               "riser.structural_outer_diameter": D_S})


def _record(tmp_path, s_mpa: float):
    cfg = _config()
    inertia = cfg.riser.bending_stiffness / cfg.riser.youngs_modulus     # EI/E [m^4]
    amp = s_mpa * 1e6 * inertia / D_S          # M with 2 M D_s / (2 I) = S [N m]
    t = np.arange(0.0, TRANSIENT + 100.0 + 0.5 / FS, 1.0 / FS)          # 50 cycles after 5 s
    n = cfg.solver.n_elements + 1
    z = np.linspace(0.0, cfg.riser.length, n)
    mom = np.zeros((t.size, n, 2))
    mom[:, NODE, 0] = amp * np.sin(2 * np.pi * F_HZ * t)
    ten = np.full((t.size, n, 2), WALL_T)
    disp = np.zeros((t.size, n, 3))
    disp[:, :, 0] = 1e-4 * np.sin(2 * np.pi * F_HZ * t)[:, None] * np.sin(np.pi * z / z[-1])
    path = record_arrays(RunArrays(t, disp, z, mom, ten, {}), cfg, f"sine{s_mpa:g}",
                         tmp_path / "runs")
    return path


@pytest.mark.parametrize("s_mpa", [100.0, 30.0], ids=["upper_segment", "lower_segment"])
def test_sine_damage_rate_is_the_closed_form_per_segment(tmp_path, s_mpa):
    ds = load_dataset(_record(tmp_path, s_mpa), progress=False)
    fa = fatigue_of(ds)
    expected = _closed_form_rate(s_mpa, F1_SEAWATER_CP)
    spot = fa.worst_spot[NODE]
    err = abs(fa.rate_per_year[NODE, spot] / expected - 1.0)
    assert err < 0.01
    counted = fa.rate_per_year[NODE, spot] / _counted_rate(s_mpa, F1_SEAWATER_CP) - 1.0
    assert abs(counted) < 1e-9                  # regression: the exact count, to rounding
    assert fa.worst_node == NODE
    assert math.degrees(fa.angles[spot]) in (0.0, 180.0)
    others = np.delete(fa.rate_per_year, NODE, axis=0)
    assert np.all(others <= 1e-12 * expected)   # no moment, constant tension: no cycles
    # life with the DFF: 1 / (DFF x rate)
    assert fa.life_years[NODE] == pytest.approx(1.0 / expected, rel=0.01)
    assert fa.settings["structural_outer_diameter_m"] == D_S


def test_riser_fatigue_with_another_curve_scales_by_the_curves(tmp_path, capsys):
    s_mpa = 100.0
    path = _record(tmp_path, s_mpa)
    assert main(["fatigue", str(path), "--json", "--quiet"]) == 0
    base = json.loads(capsys.readouterr().out)
    assert main(["fatigue", str(path), "--sn-curve", "D", "--environment", "air",
                 "--scf", "1.5", "--dff", "3", "--json", "--quiet"]) == 0
    other = json.loads(capsys.readouterr().out)
    ratio = (_closed_form_rate(1.5 * s_mpa, D_AIR) / _closed_form_rate(s_mpa, F1_SEAWATER_CP))
    got = other["worst"]["damage_rate_per_year"] / base["worst"]["damage_rate_per_year"]
    assert got == pytest.approx(ratio, rel=0.01)
    assert other["worst"]["life_years"] == pytest.approx(
        1.0 / (3.0 * other["worst"]["damage_rate_per_year"]), rel=1e-9)
    assert other["sn_curve"].startswith("DNV-RP-C203 D (air)")


def test_riser_analyze_json_has_the_fatigue_section_and_plot(tmp_path, capsys):
    path = _record(tmp_path, 100.0)
    out = tmp_path / "analysis"
    assert main(["analyze", str(path), "--out", str(out), "--json", "--quiet"]) == 0
    summary = json.loads(capsys.readouterr().out)
    fa = summary["fatigue"]
    n = 11
    for key in ("damage", "damage_rate_per_year", "life_years", "hot_spot_angle_deg",
                "elevation_m"):
        assert len(fa["per_node"][key]) == n, key
    assert fa["worst"]["node"] == NODE
    for key in ("elevation_m", "hot_spot_angle_deg", "damage", "damage_rate_per_year",
                "life_years"):
        assert fa["worst"][key] is not None, key
    assert fa["worst"]["damage_rate_per_year"] == pytest.approx(
        _closed_form_rate(100.0, F1_SEAWATER_CP), rel=0.01)
    assert (out / "fatigue.png").stat().st_size > 10_000
    assert summary["files"]["plots"]["fatigue"].endswith("fatigue.png")


def test_a_user_curve_replaces_the_class(tmp_path):
    """fatigue.sn_user [log_a1, m1, log_a2, m2, n_switch]: a single slope m = 4, log a = 13."""
    s_mpa = 100.0
    ds = load_dataset(_record(tmp_path, s_mpa), progress=False)
    user = (13.0, 4.0, 13.0, 4.0, 1e7)
    fa = fatigue_of(ds, ds.config.replace(**{"fatigue.sn_user": list(user)}))
    expected = _closed_form_rate(s_mpa, user)
    assert fa.rate_per_year[NODE].max() == pytest.approx(expected, rel=0.01)
    assert fa.rate_per_year[NODE].max() == pytest.approx(_counted_rate(s_mpa, user), rel=1e-9)


def test_fatigue_keys_are_validated_and_the_structural_diameter_defaults_to_d_o():
    from riser_ros.model import ConfigError
    from riser_ros.model.structure.effective_tension import LineProperties
    assert LineProperties.from_config(Config()).structural_diameter == Config().riser.outer_diameter
    assert LineProperties.from_config(_config()).structural_diameter == D_S
    for key, value, match in (("fatigue.environment", "brine", "air, seawater_cp"),
                              ("fatigue.sn_curve", "Z9", "B1"),
                              ("fatigue.sn_user", [12.0, 3.0, 15.0], "log_a1, m1"),
                              ("riser.structural_outer_diameter", 0.01, "inner_diameter"),
                              ("fatigue.scf", 0.0, r"\(0, 100\]")):
        with pytest.raises(ConfigError, match=match):
            Config().replace(**{key: value})
