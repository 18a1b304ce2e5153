"""Shared small fixtures of the physics test suite.

Everything a test compares against is computed in the test itself from the configuration's
*inputs* (length, diameters, masses, tension) by the closed forms of docs/physics.md §12, never taken
from the code under test.
"""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Callable

import pytest

from riser_ros.model import Config, load_config

#: The package's config/ directory.
CONFIG_DIR = Path(__file__).resolve().parent.parent / "config"
#: config/riser.yaml as a structure only: VIV and the tensioner spring off (a constant top
#: tension, the closed forms' assumption) and dt = 1 ms, for the tests of the structure, the
#: loads and the numerics; the default riser (VIV on, the spring, 0.5 ms) is tested as it is
#: where the test is about it.
PLAIN = ("viv.enabled=false", "riser.top_spring=0.0", "solver.dt=0.001")


def pytest_configure(config: pytest.Config) -> None:
    """One private temp folder for the session, removed at its end: whatever the tests, the
    nodes and tools they start (TMPDIR is inherited) or pytest's tmp_path write to a temp
    folder goes there and not into the system's (launch_ros, for one, leaves a
    ``launch_params_*`` file per node it starts)."""
    config.riser_tmpdir = tempfile.mkdtemp(prefix="riser_tests_")
    os.environ["TMPDIR"] = tempfile.tempdir = config.riser_tmpdir


def pytest_unconfigure(config: pytest.Config) -> None:
    shutil.rmtree(getattr(config, "riser_tmpdir", ""), ignore_errors=True)


@pytest.fixture(scope="session")
def config_dir() -> Path:
    """The directory holding config/riser.yaml and config/deepwater_ttr.yaml."""
    return CONFIG_DIR


@pytest.fixture(scope="session")
def delta_flume() -> Config:
    """The Delta Flume riser of config/riser.yaml (docs/physics.md §2) as a structure
    (:data:`PLAIN`: no VIV, no top spring, dt 1 ms)."""
    return load_config(CONFIG_DIR / "riser.yaml", PLAIN)


@pytest.fixture(scope="session")
def weightless(delta_flume: Config) -> Config:
    """The Delta Flume riser with gravity 0 [m/s^2]: zero submerged weight, so the effective
    tension is the top tension T_top [N] all along (no internal or external pressure)."""
    return delta_flume.replace(**{"fluid.gravity": 0.0})


@pytest.fixture(scope="session")
def transverse_mass() -> Callable[[Config], float]:
    """m_t = m_s + m_i + C_a rho_w A_o [kg/m] of a config whose mass_per_length includes the
    contents (the Delta Flume convention), computed from the inputs."""
    def m_t(cfg: Config) -> float:
        assert cfg.riser.mass_includes_contents
        a_o = math.pi * cfg.riser.outer_diameter**2 / 4.0
        return (cfg.riser.mass_per_length
                + cfg.hydro.added_mass_coefficient * cfg.fluid.water_density * a_o)
    return m_t


@pytest.fixture(scope="session")
def submerged_weight() -> Callable[[Config], float]:
    """w_s = (m_s + m_i - rho_w A_o) g [N/m] of a contents-inclusive config."""
    def w_s(cfg: Config) -> float:
        assert cfg.riser.mass_includes_contents
        a_o = math.pi * cfg.riser.outer_diameter**2 / 4.0
        return (cfg.riser.mass_per_length - cfg.fluid.water_density * a_o) * cfg.fluid.gravity
    return w_s


@pytest.fixture(scope="session")
def beam_frequency() -> Callable[[int, float, float, float, float], float]:
    """f_n [Hz] of a uniformly tensioned pinned–pinned beam (docs/physics.md §12):
    f_n = (n / 2L) sqrt(T / m) sqrt(1 + n^2 pi^2 EI / (T L^2)); arguments
    (n, L [m], T [N], EI [N m^2], m [kg/m])."""
    def f_n(n: int, length: float, tension: float, ei: float, mass: float) -> float:
        return (n / (2.0 * length) * math.sqrt(tension / mass)
                * math.sqrt(1.0 + n**2 * math.pi**2 * ei / (tension * length**2)))
    return f_n


@pytest.fixture
def tiny_disk(tmp_path):
    """A 256 KiB tmpfs: a real full disk for the recorder (the tests run as root in CI)."""
    if os.geteuid() != 0:
        pytest.fail("the full-disk test mounts a tmpfs and needs root (CI runs as root)")
    d = tmp_path / "full"
    d.mkdir()
    subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(d)], check=True)
    yield d
    subprocess.run(["umount", "-l", str(d)], check=False)
