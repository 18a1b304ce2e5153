"""The step kernel's Numba cache (riser_ros/model/solver/kernel_cache.py) and the start that never
waits for its compile (Simulator's kernel_compile="background").

- The cache's stamp is the contents of every Numba module under riser_ros/model and of the
  package modules they import from: new mtimes (a reinstall) keep it, an edit of
  banded_kernel.py (which run_steps calls, and which Numba's own stamp of step_kernel.py
  would not see) changes it, and so does an edit of viv/synchronisation.py or
  viv/synchronisation_coupling.py, whose row constants the kernel freezes (imported from
  another subpackage: ``from ..viv.synchronisation import ON``); an edit of a module the
  kernels do not import leaves it. Before, ``make run``'s reinstall made every start compile
  again (the cache was flushed as older than the sources).
- Every Numba module imports kernel_cache before it defines a kernel (the locator must be in
  place when Numba looks for the cache of its first @njit function).
- Its directory, named after the sources' digest (every copy of the same sources shares
  it): in NUMBA_CACHE_DIR when set, else the user's cache, else the package's __pycache__,
  else the temporary directory (an installed package can always write one).
- A cold cache: the simulator steps with numpy at once, a child process compiles, the steps
  switch to the compiled kernel; the run (from rest under the current: the riser moves)
  then agrees with a compiled-only run to the two kernels' agreement (positions 1e-11
  relative, test_step_kernel.py's bound), and the next start loads the kernel before its
  first step, with no child.

Each check runs in a fresh interpreter (the cache place is chosen once per process).
"""

from __future__ import annotations

import ast
import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
MODEL = REPO / "riser_ros" / "model"
CONFIG = REPO / "config" / "riser.yaml"
#: test_step_kernel.py's agreement of the two kernels' positions (relative) [-].
POSITIONS_RTOL = 1e-11


def _python(code: str, env: dict[str, str] | None = None, path: Path = REPO,
            timeout: float = 600) -> dict:
    env = dict(os.environ if env is None else env,
               PYTHONPATH=str(path), OPENBLAS_NUM_THREADS="1")
    # run in ``path``: ``python -c`` puts its working directory first on sys.path
    res = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], env=env, cwd=path,
                         capture_output=True, text=True, timeout=timeout)
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout.splitlines()[-1])


def _copy_package(tmp: Path) -> Path:
    """A copy of the package's source (its own model directory, so its own cache place)."""
    shutil.copytree(REPO / "riser_ros", tmp / "riser_ros",
                    ignore=shutil.ignore_patterns("__pycache__"))
    return tmp


DIGEST = """
    import json, os
    from riser_ros.model.solver import kernel_cache as kc
    print(json.dumps({"sources": [os.path.relpath(p, kc.MODEL_DIR) for p in kc.kernel_sources()],
                      "digest": kc.sources_digest().hex(), "dir": kc.cache_directory()}))
"""


def test_the_stamp_is_the_contents_of_every_numba_module(tmp_path):
    root = _copy_package(tmp_path)
    first = _python(DIGEST, path=root)
    # the kernels, what they call and the modules whose constants they freeze, by their
    # paths under riser_ros/model (the imports read from the two kernel modules by hand)
    assert set(first["sources"]) == {"solver/banded.py", "solver/banded_kernel.py",
                                     "solver/step_kernel.py", "viv/synchronisation.py",
                                     "viv/synchronisation_coupling.py"}
    model = root / "riser_ros" / "model"
    for f in model.rglob("*.py"):       # what a reinstall does: every file new, same bytes
        os.utime(f, (1.0e9, 1.0e9))
    assert _python(DIGEST, path=root)["digest"] == first["digest"]
    with (model / "solver" / "banded_kernel.py").open("a") as fh:
        fh.write("\n# an edit of the banded solves\n")
    assert _python(DIGEST, path=root)["digest"] != first["digest"]


def test_the_stamp_follows_the_constants_the_kernel_freezes(tmp_path):
    """An edit of the synchronisation model's row constants (viv/, imported by
    solver/step_kernel.py as ``from ..viv.synchronisation import ...``) changes the stamp, as
    does one of the coupling's rows; one of a module the kernels do not import does not."""
    root = _copy_package(tmp_path)
    model = root / "riser_ros" / "model"
    digests = [_python(DIGEST, path=root)["digest"]]
    for edited in ("viv/synchronisation.py", "viv/synchronisation_coupling.py"):
        with (model / edited).open("a") as fh:
            fh.write("\n# an edit of the rows\n")
        digests.append(_python(DIGEST, path=root)["digest"])
    assert len(set(digests)) == 3
    with (model / "structure" / "modes.py").open("a") as fh:
        fh.write("\n# not the kernel's\n")
    assert _python(DIGEST, path=root)["digest"] == digests[-1]


def test_every_numba_module_places_the_cache_before_its_kernels():
    """Each module under riser_ros/model that imports numba imports kernel_cache (``from .
    import kernel_cache``) above its first @njit function, so the locator is in place
    (kernel_cache itself names numba only to place the others' cache)."""
    numba_modules = [p for p in MODEL.rglob("*.py")
                     if "from numba import" in p.read_text() and p.name != "kernel_cache.py"]
    assert {p.relative_to(MODEL).as_posix() for p in numba_modules} == {
        "solver/banded_kernel.py", "solver/step_kernel.py"}
    for path in numba_modules:
        tree = ast.parse(path.read_text())
        cache_line = min(n.lineno for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)
                         and n.level == 1 and any(a.name == "kernel_cache" for a in n.names))
        kernels = [n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)
                   and any("njit" in ast.unparse(d) for d in n.decorator_list)]
        assert kernels, path
        first = min(d.lineno for n in kernels for d in n.decorator_list)
        assert cache_line < first, (path, cache_line, first)


def test_the_cache_goes_where_the_package_can_write(tmp_path):
    root = _copy_package(tmp_path / "src")
    home = tmp_path / "home"
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME")}
    env["HOME"] = str(home)
    first = _python(DIGEST, env, root)
    tag = "kernel_" + first["digest"][:16]
    # the user's cache, named after the sources: every copy of them shares it
    assert first["dir"] == str(home / ".cache" / "riser_ros" / tag)
    assert _python(DIGEST, dict(env, NUMBA_CACHE_DIR=str(tmp_path / "nc")), root)["dir"] \
        == str(tmp_path / "nc" / "riser_ros" / tag)
    # no writable home (a file where it would be; root ignores permission bits): the
    # package's own __pycache__ ...
    (tmp_path / "nohome").write_text("a file, not a directory")
    env_nohome = dict(env, HOME=str(tmp_path / "nohome"))
    pycache = root / "riser_ros" / "model" / "__pycache__"
    assert _python(DIGEST, env_nohome, root)["dir"] == str(pycache)
    # ... and a read-only install as well: the temporary directory
    shutil.rmtree(pycache, ignore_errors=True)
    pycache.write_text("not a directory")
    (tmp_path / "tmp").mkdir()
    env_tmp = dict(env_nohome, TMPDIR=str(tmp_path / "tmp"))
    assert _python(DIGEST, env_tmp, root)["dir"].startswith(str(tmp_path / "tmp"))


BACKGROUND = """
    import json, time
    import numpy as np
    from riser_ros.model import Simulator, load_config
    # the riser as a structure (no VIV): a VIV run, sensitive to its start, would carry the
    # switch's rounding difference growing with it
    cfg = load_config({cfg!r}, ["solver.n_elements=40", "viv.enabled=false",
                                "riser.top_spring=0.0"])
    sim = Simulator(cfg, start="rest", kernel_compile="background")   # moving: from rest
    started_on = sim.kernel
    child = sim._kernels.background.pid if sim._kernels.background is not None else None
    deadline = time.monotonic() + 900
    while sim.kernel_switch_time is None and time.monotonic() < deadline:
        sim.step(20)
        time.sleep(0.01)     # about real time, as the node steps
    sim.step(1000)
    steps = sim.step_count
    ref = Simulator(cfg, start="rest")         # compiled from the first step (cache warm now)
    ref.step(steps)
    n = sim.n
    u, u_ref = sim.buf[:, :n], ref.buf[:, :n]
    print(json.dumps({{"started_on": started_on, "child": child, "switch": sim.kernel_switch_time,
                      "kernel": sim.kernel, "ref_kernel": ref.kernel, "steps": steps,
                      "rel": float(np.abs(u - u_ref).max() / np.abs(u_ref).max())}}))
"""

LATER = """
    import json
    from riser_ros.model import Simulator, load_config
    sim = Simulator(load_config({cfg!r}, ["solver.n_elements=40"]), kernel_compile="background")
    print(json.dumps({{"kernel": sim.kernel, "background": sim._kernels.background is not None}}))
"""


def test_a_cold_cache_starts_on_numpy_and_switches_to_the_compiled_kernel(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    out = _python(BACKGROUND.format(cfg=str(CONFIG)), env, timeout=1200)
    assert out["started_on"] == "numpy" and out["child"] is not None
    assert out["switch"] is not None and out["switch"] > 0.0
    assert out["kernel"] == "compiled" and out["ref_kernel"] == "compiled"
    assert out["rel"] <= POSITIONS_RTOL
    later = _python(LATER.format(cfg=str(CONFIG)), env)
    assert later == {"kernel": "compiled", "background": False}
