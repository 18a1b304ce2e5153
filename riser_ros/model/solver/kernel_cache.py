"""Numba's cache of the compiled step kernel: where it lives, when it is fresh, and compiling
it in a background process so that a start never waits for the compile.

Importing this module (each Numba kernel module of the package does, before it defines a
kernel) puts a cache locator of ours in front of Numba's own for the functions of
``riser_ros/model`` and its subpackages:

- the source stamp is one digest of every module under ``riser_ros/model`` that uses Numba and
  of the package modules those import from (:func:`kernel_sources`; relative imports such as
  ``from ..viv.synchronisation import ON`` are resolved from the importing module's package),
  not only the file that defines the function: run_steps calls the banded solves of
  banded_kernel.py and freezes the row constants of viv/synchronisation.py and
  viv/synchronisation_coupling.py, which Numba alone would not see change. The digest is of
  the contents (and the paths under ``riser_ros/model``), so a reinstall (``pip install
  --force-reinstall``, which ``make run`` does, gives every file a new mtime) keeps the cache;
- the cache directory (:func:`cache_directory`) is named after that digest, in the first
  writable of: ``NUMBA_CACHE_DIR/riser_ros`` if set, the user's cache
  ``$XDG_CACHE_HOME/riser_ros`` (default ``~/.cache/riser_ros``), the package's own
  ``riser_ros/model/__pycache__`` (no writable home), the temporary directory
  ``riser_ros-<uid>``. So every copy of the same sources shares one compile (``make install``
  compiles for the installed package, and ``make run``, which imports the checkout, finds it;
  so does a colcon install of the same sources), and a read-only site-packages is no obstacle.

:class:`BackgroundCompile` runs ``python -m riser_ros.model.solver.kernel_cache`` with a config on
its stdin: that child builds a :class:`~.simulator.Simulator` for the config with
``kernel_compile="wait"``, i.e. through the simulator's own compile path (whatever the
kernel's signature is today), which compiles the kernel and stores it in the cache, then
exits 0. It runs in a session of its own at a lower priority and is not tied to its parent:
a terminal's Ctrl-C does not reach it, and a short run that ends first leaves it to finish,
so that the next start finds the cache warm. One compile at a time per cache directory: the
child holds a lock file there (with its pid); a start that finds it held starts no child
and waits for that compile instead.
"""

from __future__ import annotations

import ast
import fcntl
import hashlib
import os
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

#: The model package's directory, riser_ros/model: the kernels (solver/) and what they import.
MODEL_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
#: The lock file a compile holds in the cache directory.
LOCK_NAME = "riser_ros_kernel.lock"

_digest: bytes | None = None
_directory: str | None = None


def _imported_modules(path: str, text: bytes) -> set[str]:
    """The files under MODEL_DIR of the package modules that the module at ``path`` imports
    with a relative import (``from .x import a``, ``from ..viv.x import a``, ``from . import
    x``), anywhere in it (a function's own imports too)."""
    package = os.path.dirname(path)
    out: set[str] = set()
    for node in ast.walk(ast.parse(text, path)):
        if not isinstance(node, ast.ImportFrom) or node.level == 0:
            continue
        base = package
        for _ in range(node.level - 1):
            base = os.path.dirname(base)
        target = os.path.join(base, *node.module.split(".")) if node.module else base
        if os.path.isfile(target + ".py"):
            out.add(target + ".py")
        elif os.path.isdir(target):   # a package: the names may be its modules
            out.update(p for p in (os.path.join(target, a.name + ".py") for a in node.names)
                       if os.path.isfile(p))
    return {p for p in out if p.startswith(MODEL_DIR + os.sep)}


def kernel_sources() -> list[str]:
    """The modules under riser_ros/model that hold Numba code (they import numba; this one
    only places their cache), and the package modules they import from (the kernels freeze
    those modules' constants, e.g. the synchronisation model's state rows, when they
    compile), sorted."""
    here = os.path.abspath(__file__)
    out: set[str] = set()
    for folder, dirs, files in os.walk(MODEL_DIR):
        dirs[:] = sorted(d for d in dirs if d != "__pycache__")
        for name in sorted(files):
            path = os.path.join(folder, name)
            if not name.endswith(".py") or path == here:
                continue
            with open(path, "rb") as fh:
                text = fh.read()
            if b"from numba import" in text:
                out.add(path)
                out.update(_imported_modules(path, text))
    out.discard(here)
    return sorted(out)


def sources_digest() -> bytes:
    """SHA-256 of the paths (under riser_ros/model) and contents of :func:`kernel_sources`
    (computed once)."""
    global _digest
    if _digest is None:
        h = hashlib.sha256()
        for path in kernel_sources():
            with open(path, "rb") as fh:
                h.update(os.path.relpath(path, MODEL_DIR).encode() + b"\0" + fh.read() + b"\0")
        _digest = h.digest()
    return _digest


def _writable(path: str) -> bool:
    try:
        os.makedirs(path, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
        return True
    except OSError:
        return False


def cache_directory() -> str:
    """The directory that holds the kernel's cache (see the module docstring; chosen once):
    named after :func:`sources_digest`, so that every copy of the same sources (a checkout
    that ``make run`` imports, its pip install, a colcon install) shares one compile."""
    global _directory
    if _directory is None:
        tag = "kernel_" + sources_digest().hex()[:16]
        user = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"),
                                                                 ".cache")
        candidates = [os.path.join(os.environ["NUMBA_CACHE_DIR"], "riser_ros", tag)
                      if os.environ.get("NUMBA_CACHE_DIR") else None,
                      os.path.join(user, "riser_ros", tag),
                      os.path.join(MODEL_DIR, "__pycache__"),
                      os.path.join(tempfile.gettempdir(), f"riser_ros-{os.getuid()}", tag)]
        _directory = next((c for c in candidates if c and _writable(c)), "")
    return _directory


def _install_locator() -> None:
    """Put :class:`_KernelLocator` first in Numba's list (once)."""
    from numba.core import caching
    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl")
    base = getattr(caching, "_CacheLocator")

    class _KernelLocator(base):
        """Numba cache locator of the kernels under riser_ros/model (see the module
        docstring)."""

        def __init__(self, py_func, py_file) -> None:
            self._lineno = py_func.__code__.co_firstlineno

        def ensure_cache_path(self) -> None:
            if not cache_directory():
                raise OSError("no writable cache directory")

        def get_cache_path(self) -> str:
            return cache_directory()

        def get_source_stamp(self) -> bytes:
            return sources_digest()

        def get_disambiguator(self) -> str:
            return str(self._lineno)

        @classmethod
        def from_function(cls, py_func, py_file):
            if not os.path.abspath(py_file).startswith(MODEL_DIR + os.sep) \
                    or not cache_directory():
                return None   # not ours, or nowhere to write: Numba's own locators
            return cls(py_func, py_file)

    if not any(getattr(c, "__name__", "") == "_KernelLocator" for c in impl._locator_classes):
        impl._locator_classes.insert(0, _KernelLocator)


class _NotCached(Exception):
    """Raised into Numba's compile by :func:`call_if_cached` to refuse compiling."""


def call_if_cached(dispatcher, args: tuple) -> bool:
    """Call the Numba ``dispatcher`` with ``args`` if that needs no compile (the signature is
    loaded or in the cache, which is then loaded); False, and no call, if it would compile."""
    from numba.core import event

    class Refuse(event.Listener):
        def on_start(self, ev) -> None:
            raise _NotCached()

        def on_end(self, ev) -> None:
            pass

    with event.install_listener("numba:compile", Refuse()):
        try:
            dispatcher(*args)
        except _NotCached:
            return False
    return True


class BackgroundCompile:
    """A child process that compiles the kernel for ``config_yaml`` (a parameter file's text)
    into the cache (see the module docstring), or, while another process's compile holds the
    lock, a wait for that one (no second child). ``finished`` once it is over; ``succeeded``
    if it ended well (then the kernel loads from the cache without compiling)."""

    def __init__(self, config_yaml: str) -> None:
        self._lock = os.path.join(cache_directory() or tempfile.gettempdir(), LOCK_NAME)
        self.proc: subprocess.Popen | None = None
        fd = os.open(self._lock, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            try:   # taken here and inherited: the child holds it until it exits
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                return   # another process compiles: wait for that one
            root = str(Path(MODEL_DIR).parent.parent)
            env = dict(os.environ, PYTHONPATH=os.pathsep.join(
                [root] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]),
                OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
            self.proc = subprocess.Popen([sys.executable, "-m", __name__],
                                         stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                         stderr=subprocess.DEVNULL, env=env, pass_fds=(fd,),
                                         start_new_session=True, preexec_fn=_lower)
            os.ftruncate(fd, 0)
            os.write(fd, f"{self.proc.pid}\n".encode())
        finally:
            os.close(fd)
        try:   # a few kB: the pipe takes it whole, the write never waits for the child
            self.proc.stdin.write(config_yaml.encode())
            self.proc.stdin.close()
        except OSError:
            pass

    @property
    def pid(self) -> int | None:
        """The child's process id (None: another process's compile is awaited)."""
        return None if self.proc is None else self.proc.pid

    @property
    def finished(self) -> bool:
        """Whether the compile is over (a non-blocking check)."""
        if self.proc is None:
            return not compile_running(self._lock)
        return self.proc.poll() is not None

    @property
    def succeeded(self) -> bool:
        """Whether the compile ended well (our child with status 0, or another's: try)."""
        return self.proc is None or self.proc.poll() == 0


def compile_running(lock: str) -> bool:
    """Whether a compile holds the lock file ``lock`` (checked without waiting)."""
    try:
        with open(lock, "a") as fh:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            fcntl.flock(fh, fcntl.LOCK_UN)
            return False
    except BlockingIOError:
        return True
    except OSError:
        return False


def end_compiles(root: str | os.PathLike[str]) -> None:
    """SIGKILL the compile children whose lock files lie under the directory ``root`` (each
    lock file holds its child's pid): for a benchmark or test that leaves cold caches behind."""
    for lock in Path(root).rglob(LOCK_NAME):
        text = lock.read_text().strip()
        if text:
            try:
                os.kill(int(text), signal.SIGKILL)
            except (ProcessLookupError, ValueError):
                pass


def _lower() -> None:
    """In the child before exec: a lower priority, so a live run keeps its pace."""
    try:
        os.nice(10)
    except OSError:
        pass


def _main() -> int:
    """The child (it holds the lock its parent took): compile the kernel for the config on
    stdin, through the simulator's own compile path."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    from ..config import config_from_yaml
    from .simulator import Simulator
    cfg = config_from_yaml(sys.stdin.read(), source="<stdin>")
    sim = Simulator(cfg.replace(**{"solver.kernel": "compiled"}), kernel_compile="wait")
    return 0 if sim.kernel == "compiled" else 1


if __name__ == "__main__":
    sys.exit(_main())
_install_locator()
