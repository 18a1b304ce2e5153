"""Configuration: the YAML files, dotted overrides, validation that names the key."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

from riser_ros.model import Config, ConfigError, apply_overrides, dump_yaml, load_config
from riser_ros.model.config import from_dict


def write_params(tmp_path: Path, params: dict, name: str = "p.yaml") -> Path:
    """A ROS 2 parameter file ``riser_node: ros__parameters: params`` in tmp_path."""
    path = tmp_path / name
    path.write_text(yaml.safe_dump({"riser_node": {"ros__parameters": params}}))
    return path


# -- the shipped files --------------------------------------------------------------------------
def test_delta_flume_file_loads(config_dir: Path) -> None:
    """config/riser.yaml holds the published Delta Flume riser (docs/physics.md §2) with VIV
    on, in the synchronisation model, at a time step its guard accepts."""
    cfg = load_config(config_dir / "riser.yaml")
    assert cfg.riser.length == 13.12
    assert cfg.riser.outer_diameter == 0.028
    assert cfg.riser.bending_stiffness == 29.88
    assert cfg.riser.mass_per_length == 1.847 and cfg.riser.mass_includes_contents
    assert cfg.riser.axial_stiffness == 5.88e6 and cfg.riser.damping_ratio == 0.0033
    assert cfg.riser.top_spring == 11400.0
    assert cfg.hydro.added_mass_coefficient == 1.0
    assert cfg.viv.enabled and cfg.viv.model == "synchronisation"
    # the VIV time step guard: dt <= D / (f_0 U) / 200 up to 1 m/s (the trial's top speed)
    f0 = cfg.viv.synchronisation_coefficients().centre_frequency
    assert cfg.solver.dt <= cfg.riser.outer_diameter / (f0 * 1.0) / 200
    assert cfg.fluid.water_density == 1000.0 and cfg.fluid.gravity == 9.81
    assert cfg.current.z_max == pytest.approx(0.45 * 13.12, rel=1e-12)


def test_deepwater_file_loads(config_dir: Path) -> None:
    """config/deepwater_ttr.yaml: the 10 3/4 in steel riser in 1500 m with a sheared profile."""
    cfg = load_config(config_dir / "deepwater_ttr.yaml")
    assert cfg.riser.length == 1500.0
    assert (cfg.riser.outer_diameter, cfg.riser.inner_diameter) == (0.273, 0.229)
    assert not cfg.riser.mass_includes_contents
    assert len(cfg.current.profile) % 3 == 0 and len(cfg.current.profile) >= 6


@pytest.mark.parametrize("name", ["riser.yaml", "deepwater_ttr.yaml"])
def test_dump_yaml_round_trips(config_dir: Path, tmp_path: Path, name: str) -> None:
    cfg = load_config(config_dir / name)
    path = tmp_path / "dumped.yaml"
    path.write_text(dump_yaml(cfg))
    again = load_config(path)
    assert again == cfg
    assert again.flat() == cfg.flat()


def test_defaults_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "defaults.yaml"
    path.write_text(dump_yaml(Config()))
    assert load_config(path) == Config()


# -- overrides ----------------------------------------------------------------------------------
def test_set_style_override(delta_flume) -> None:
    cfg = apply_overrides(delta_flume, ["riser.top_tension=1200"])
    assert cfg.riser.top_tension == 1200.0 and isinstance(cfg.riser.top_tension, float)
    assert cfg.riser.length == delta_flume.riser.length
    assert delta_flume.riser.top_tension == 1000.0  # the original is frozen and unchanged


@pytest.mark.parametrize("override, key, value", [
    ("solver.n_elements=40", "solver.n_elements", 40),
    ("current.direction=-30.5", "current.direction", -30.5),
    ("viv.enabled=true", "viv.enabled", True),
    ("current.profile=[0, 0.1, 0, 13.12, 0.5, 0.2]", "current.profile",
     [0.0, 0.1, 0.0, 13.12, 0.5, 0.2]),  # flat() gives plain lists
    ("solver.dt=5e-4", "solver.dt", 5e-4),
])
def test_override_types(delta_flume, override: str, key: str, value) -> None:
    assert apply_overrides(delta_flume, [override]).flat()[key] == value


def test_overrides_apply_after_the_file(config_dir: Path) -> None:
    cfg = load_config(config_dir / "riser.yaml", overrides=["riser.top_tension=1610",
                                                            "current.speed=0.9"])
    assert (cfg.riser.top_tension, cfg.current.speed) == (1610.0, 0.9)


def test_replace_with_dotted_names(delta_flume) -> None:
    cfg = delta_flume.replace(**{"current.speed": 0.8, "solver.rho_inf": 1.0})
    assert (cfg.current.speed, cfg.solver.rho_inf) == (0.8, 1.0)


# -- errors that name the key -------------------------------------------------------------------
def test_unknown_key_in_file(tmp_path: Path) -> None:
    path = write_params(tmp_path, {"riser": {"lenght": 13.0}})
    with pytest.raises(ConfigError, match=r"riser\.lenght: unknown configuration key"):
        load_config(path)


def test_unknown_key_in_override(delta_flume) -> None:
    with pytest.raises(ConfigError, match=r"riser\.lenght"):
        apply_overrides(delta_flume, ["riser.lenght=13"])


def test_unknown_section(tmp_path: Path) -> None:
    path = write_params(tmp_path, {"rizer": {"length": 13.0}})
    with pytest.raises(ConfigError, match=r"rizer: unknown configuration section"):
        load_config(path)


@pytest.mark.parametrize("params, key", [
    ({"riser": {"length": "long"}}, "riser.length"),
    ({"solver": {"n_elements": 10.5}}, "solver.n_elements"),
    ({"riser": {"mass_includes_contents": "maybe"}}, "riser.mass_includes_contents"),
    ({"current": {"profile": ["a", 1, 2]}}, "current.profile"),
    ({"riser": {"top_tension": True}}, "riser.top_tension"),
])
def test_wrong_type(tmp_path: Path, params: dict, key: str) -> None:
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        load_config(write_params(tmp_path, params))


@pytest.mark.parametrize("override, key", [
    ("riser.outer_diameter=-0.028", "riser.outer_diameter"),
    ("riser.inner_diameter=0.03", "riser.inner_diameter"),   # larger than D_o
    ("riser.damping_ratio=1.5", "riser.damping_ratio"),
    ("solver.rho_inf=1.2", "solver.rho_inf"),
    ("solver.dt=0", "solver.dt"),
    ("solver.n_elements=1", "solver.n_elements"),
    ("hydro.drag_coefficient=-1", "hydro.drag_coefficient"),
    ("current.speed=12", "current.speed"),
    ("current.profile=[0, 1]", "current.profile"),
    ("riser.length=.nan", "riser.length"),
])
def test_out_of_range(delta_flume, override: str, key: str) -> None:
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        apply_overrides(delta_flume, [override])


def test_override_without_equals(delta_flume) -> None:
    with pytest.raises(ConfigError, match="key=value"):
        apply_overrides(delta_flume, ["riser.top_tension"])


def test_not_a_mapping() -> None:
    with pytest.raises(ConfigError, match="mapping"):
        from_dict(["riser"])


# -- which section of a parameter file is read (ROS 2's rules) ----------------------------------
def write_nodes(tmp_path: Path, nodes: dict) -> Path:
    """A parameter file ``{node: {ros__parameters: params}}`` for each node of ``nodes``."""
    path = tmp_path / "nodes.yaml"
    path.write_text(yaml.safe_dump({n: {"ros__parameters": p} for n, p in nodes.items()}))
    return path


@pytest.mark.parametrize("nodes, found", [
    ({"other_node": {"riser": {"length": 5.0}}}, "other_node"),
    ({"other_node": {"riser": {"length": 5.0}}, "riser_scenario": {"scenario_file": "s.yaml"}},
     "other_node, riser_scenario"),
])
def test_a_file_for_other_nodes_is_refused_naming_the_nodes_found(tmp_path: Path, nodes,
                                                                   found) -> None:
    with pytest.raises(ConfigError, match=r"no section for riser_node or /\*\* "
                                          rf"\(nodes found: {found}\)"):
        load_config(write_nodes(tmp_path, nodes))


def test_other_nodes_sections_are_ignored(tmp_path: Path) -> None:
    path = write_nodes(tmp_path, {"riser_scenario": {"scenario_file": "s.yaml"},
                                  "riser_node": {"riser": {"length": 5.0}},
                                  "other_node": {"riser": {"length": 7.0}}})
    cfg = load_config(path)
    assert cfg.riser.length == 5.0
    assert cfg.replace(**{"riser.length": 13.12}) == Config()   # nothing else was read


def test_the_node_section_overrides_the_wildcard_key_by_key(tmp_path: Path) -> None:
    """ROS 2 applies ``/**`` first and the node's own section over it, parameter by
    parameter; the wildcard's parameters of other nodes (scenario_file) are not ours."""
    path = write_nodes(tmp_path, {
        "riser_node": {"riser": {"length": 6.0}, "solver": {"dt": 0.002}},
        "/**": {"use_sim_time": True, "scenario_file": "s.yaml",
                "riser": {"length": 5.0, "top_tension": 1200.0}},
    })
    cfg = load_config(path)
    assert (cfg.riser.length, cfg.riser.top_tension, cfg.solver.dt) == (6.0, 1200.0, 0.002)


def test_the_wildcard_section_alone_is_read(tmp_path: Path) -> None:
    path = write_nodes(tmp_path, {"/**": {"riser": {"top_tension": 1300.0}},
                                  "riser_scenario": {"scenario_file": "s.yaml"}})
    assert load_config(path).riser.top_tension == 1300.0


def test_a_plain_nested_mapping_is_read_as_the_parameters(tmp_path: Path) -> None:
    path = tmp_path / "plain.yaml"
    path.write_text(yaml.safe_dump({"riser": {"top_tension": 1400.0}}))
    assert load_config(path).riser.top_tension == 1400.0


def test_sections_beside_node_sections_are_refused(tmp_path: Path) -> None:
    path = tmp_path / "mixed.yaml"
    path.write_text(yaml.safe_dump({"riser_node": {"ros__parameters": {}},
                                    "riser": {"length": 5.0}}))
    with pytest.raises(ConfigError, match=r"\['riser'\] beside node sections"):
        load_config(path)


# -- the declarations -------------------------------------------------------------------------
def _custom(name: str) -> dict:
    """viv.coefficients custom for a key the named sets fix (read only with custom)."""
    from riser_ros.model.config import VivConfig
    section, _, key = name.partition(".")
    return {"viv.coefficients": "custom"} if section == "viv" and key in \
        VivConfig.CUSTOM_KEYS else {}


def _beyond_tension_limit(name: str, value: float) -> bool:
    """Whether the default riser with ``name`` set to ``value`` has its top tension plus
    variation beyond max_top_tension, or (when that is negative) the yield load sigma_y EA / E."""
    r = {f: getattr(Config().riser, f) for f in ("top_tension", "tension_amplitude",
                                                 "max_top_tension", "yield_stress",
                                                 "axial_stiffness", "youngs_modulus")}
    section, _, key = name.partition(".")
    if section != "riser" or key not in r:
        return False
    r[key] = value
    limit = (r["max_top_tension"] if r["max_top_tension"] >= 0
             else r["yield_stress"] * r["axial_stiffness"] / r["youngs_modulus"])
    return r["top_tension"] + r["tension_amplitude"] > limit


def test_every_key_is_declared_once_with_unit_meaning_and_range() -> None:
    """Every Config key has a declaration; every number has an interval whose ends the core
    accepts (closed) or refuses (open), and refuses the next float beyond either end."""
    import math

    from riser_ros.model.config import declarations
    rows = declarations()
    assert [name for name, _, _ in rows] == list(Config().flat())
    for name, default, spec in rows:
        assert spec.unit and spec.meaning, name
        if isinstance(default, bool) or not isinstance(default, (int, float)):
            assert spec.interval is None, name
            continue
        iv = spec.interval
        assert iv is not None, name
        for end, is_open, outward in ((iv.low, iv.low_open, -math.inf),
                                      (iv.high, iv.high_open, math.inf)):
            beyond = math.nextafter(end, outward)
            if isinstance(default, int):
                end, beyond = int(end), int(end) + (1 if outward > 0 else -1)
            ok = [end] if not is_open else []
            refused = [beyond] + ([end] if is_open else [])
            for v in ok:
                if name == "riser.inner_diameter" and v >= 0.028:
                    continue                     # also below riser.outer_diameter
                if name in ("top.offset_x", "top.offset_y", "top.motion_amplitude") \
                        and abs(v) > 1.312:
                    continue                     # also within top.max_offset (0.1 L)
                if name == "riser.tension_amplitude" and v >= 1000.0:
                    continue                     # also below riser.top_tension
                if _beyond_tension_limit(name, v):
                    continue                     # also within riser's top-tension limit
                if (name == "viv.half_band" and v >= 0.18) or (
                        name == "viv.centre_frequency" and v <= 0.08):
                    continue                     # the band f_0 +- df stays positive
                Config().replace(**{name: v, **_custom(name)})
            for v in refused:
                with pytest.raises(ConfigError, match=re.escape(f"{name}: must be in {iv}")):
                    Config().replace(**{name: v, **_custom(name)})


@pytest.mark.parametrize("key, value", [
    ("riser.damping_ratio", 1.0), ("solver.dt", 0.0), ("riser.top_tension", 0.0),
    ("riser.top_tension", 1.0e9), ("current.speed", 10.000001), ("viv.seed", -1),
])
def test_the_ends_the_review_found(delta_flume, key: str, value) -> None:
    with pytest.raises(ConfigError, match=re.escape(key)):
        delta_flume.replace(**{key: value})
