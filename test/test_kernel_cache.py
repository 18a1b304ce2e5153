"""The step kernel's Numba cache (riser_ros/model/kernel_cache.py) and the start that never
waits for its compile (Simulator's kernel_compile="background").

- The cache's stamp is the contents of every Numba module of riser_ros/model: new mtimes (a
  reinstall) keep it, an edit of banded_kernel.py (which run_steps calls, and which Numba's
  own stamp of step_kernel.py would not see) changes it. Before, ``make run``'s reinstall
  made every start compile again (the cache was flushed as older than the sources).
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

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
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
    import json
    from riser_ros.model import kernel_cache as kc
    print(json.dumps({"sources": [p.rsplit("/", 1)[1] for p in kc.kernel_sources()],
                      "digest": kc.sources_digest().hex(), "dir": kc.cache_directory()}))
"""


def test_the_stamp_is_the_contents_of_every_numba_module(tmp_path):
    root = _copy_package(tmp_path)
    first = _python(DIGEST, path=root)
    assert {"banded_kernel.py", "step_kernel.py"} <= set(first["sources"])
    assert "kernel_cache.py" not in first["sources"]
    model = root / "riser_ros" / "model"
    for f in model.glob("*.py"):        # what a reinstall does: every file new, same bytes
        os.utime(f, (1.0e9, 1.0e9))
    assert _python(DIGEST, path=root)["digest"] == first["digest"]
    with (model / "banded_kernel.py").open("a") as fh:
        fh.write("\n# an edit of the banded solves\n")
    assert _python(DIGEST, path=root)["digest"] != first["digest"]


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
    child = sim._background.pid if sim._background is not None else None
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
    print(json.dumps({{"kernel": sim.kernel, "background": sim._background is not None}}))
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
