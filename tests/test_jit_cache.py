"""The compiled kernels' on-disk cache: a read-only install caches in the user's cache
directory, a second process does not recompile, any kernel source change recompiles,
and the first compile says so on stderr."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import drake_snake

PACKAGE = Path(drake_snake.__file__).resolve().parent

#: a small kernel module added to the copied package (compiles in about a second)
PROBE = '''"""A probe kernel for the cache test."""

from drake_snake._jit import announce_compile, jit


@jit
def twice(x):
    return 2.0 * x


def run():
    announce_compile(twice, "probe")
    return twice(2.0)
'''

SCRIPT = """
import drake_snake, drake_snake._jit as j
from drake_snake import _probe
assert _probe.run() == 4.0
print(drake_snake.__file__)
print(j.CACHE_DIR)
print(sum(_probe.twice.stats.cache_hits.values()))
"""


def _read_only_runner(site):
    """A command prefix running a shell command with ``site`` read-only, or None."""
    if os.geteuid() != 0:
        return lambda cmd: [
            "sh",
            "-c",
            f"chmod -R a-w {site} && {cmd}; s=$?; chmod -R u+w {site}; exit $s",
        ]
    if shutil.which("unshare") is None:
        return None
    probe = subprocess.run(
        [
            "unshare",
            "-m",
            "sh",
            "-c",
            f"mount --bind {site} {site} && mount -o remount,bind,ro {site} {site}",
        ],
        capture_output=True,
    )
    if probe.returncode != 0:
        return None
    return lambda cmd: [
        "unshare", "-m", "sh", "-c",
        f"mount --bind {site} {site} && mount -o remount,bind,ro {site} {site} && {cmd}",
    ]  # fmt: skip


def test_read_only_install_caches_in_the_user_dir_and_any_kernel_change_recompiles(tmp_path):
    site = tmp_path / "site"
    pkg = site / "drake_snake"
    shutil.copytree(PACKAGE, pkg, ignore=shutil.ignore_patterns("__pycache__"))
    (pkg / "_probe.py").write_text(PROBE)
    runner = _read_only_runner(site)
    if runner is None:
        pytest.skip("cannot make a directory read-only here (root without mount namespaces)")
    cache = tmp_path / "cache"
    env = dict(os.environ, PYTHONPATH=str(site), NUMBA_CACHE_DIR=str(cache))
    script = tmp_path / "probe_run.py"
    script.write_text(SCRIPT)

    def run():
        cmd = f"{sys.executable} {script}"
        out = subprocess.run(runner(cmd), env=env, capture_output=True, text=True, cwd=tmp_path)
        assert out.returncode == 0, out.stderr
        return out.stdout.split("\n"), out.stderr

    (file, cache_dir, hits, *_), err = run()
    assert Path(file).resolve() == (pkg / "__init__.py").resolve()
    assert Path(cache_dir).parent == cache  # the package dir is read-only: the user dir
    assert int(hits) == 0
    assert err.count("compiling the probe kernels") == 1, err
    # and when the compile ends, how long it took
    (timed,) = [line for line in err.splitlines() if "compiled the probe kernels in" in line]
    assert float(timed.split(" in ")[1].removesuffix(" s")) >= 0.0, timed
    # a second process loads the kernel from the cache, silently
    (_, cache_dir_2, hits, *_), err = run()
    assert cache_dir_2 == cache_dir and int(hits) == 1 and "compiling" not in err, err
    # a change in any kernel source (here not the probe's own file) recompiles
    kin = pkg / "solvers" / "kinematics.py"
    kin.write_text(kin.read_text() + "\n# changed\n")
    (_, cache_dir_3, hits, *_), err = run()
    assert cache_dir_3 != cache_dir and int(hits) == 0
    assert err.count("compiling the probe kernels") == 1, err


FALLBACK = """
import sys
import types
import numba.core.caching as caching
# as if numba had dropped the cache internals that _jit.py uses (numba itself keeps the rest)
fake = types.ModuleType(caching.__name__)
fake.__dict__.update({k: v for k, v in vars(caching).items() if k != "_CacheLocator"})
sys.modules[caching.__name__] = fake
from drake_snake import _jit
assert _jit.CACHE_DIR is None, _jit.CACHE_DIR
def twice(x):
    return 2.0 * x
kernel = _jit.jit(twice)
assert not isinstance(kernel._cache, _jit._KernelCache)
_jit.announce_compile(kernel, "fallback probe")
assert kernel(2.0) == 4.0
leaf = _jit.jit_leaf(twice)
assert leaf(3.0) == 6.0
print("ran")
"""


def test_a_numba_without_the_cache_internals_still_runs_the_kernels(tmp_path):
    """The cache rests on numba internals: without them (a numba beyond the pinned range)
    the kernels compile and run uncached, and stderr says why and how long it took."""
    proc = subprocess.run(
        [sys.executable, "-c", FALLBACK], capture_output=True, text=True, cwd=tmp_path
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "ran"
    assert "lacks the cache internals drake_snake uses" in proc.stderr, proc.stderr
    assert "compiling the fallback probe kernels once" in proc.stderr
    assert "no writable cache" in proc.stderr
    assert "compiled the fallback probe kernels in" in proc.stderr


def test_the_numba_pin_covers_the_installed_numba():
    """pyproject's numba range (the versions whose internals _jit.py uses) holds the numba
    these tests run on."""
    import re

    import numba

    text = (PACKAGE.parent / "pyproject.toml").read_text(encoding="utf-8")
    (spec,) = re.findall(r'"numba(>=[^"]*)"', text)
    lower, upper = re.fullmatch(r">=([\d.]+),<([\d.]+)", spec).groups()
    version = tuple(int(p) for p in numba.__version__.split(".")[:2])
    as_tuple = lambda v: tuple(int(p) for p in v.split("."))  # noqa: E731
    assert as_tuple(lower) <= version < as_tuple(upper), (spec, numba.__version__)


def test_a_kernel_numba_cannot_cache_warns_and_runs():
    """numba's "cannot cache" warning (a kernel calling through a ctypes pointer uses
    dynamic globals) names the kernel's file: it is a warning, not an AttributeError
    from the package's cache locator, and the kernel still runs."""
    import ctypes
    import ctypes.util
    import warnings

    from drake_snake import _jit

    libc = ctypes.CDLL(ctypes.util.find_library("c"))
    c_abs = libc.abs
    c_abs.argtypes, c_abs.restype = [ctypes.c_int], ctypes.c_int
    ns = {"c_abs": c_abs}
    probe_file = PACKAGE / "_uncachable_probe.py"  # never written: only the code's name
    exec(compile("def probe(x):\n    return c_abs(x)\n", str(probe_file), "exec"), ns)
    kernel = _jit.jit(ns["probe"])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert kernel(-3) == 3
    messages = [str(w.message) for w in caught]
    if _jit.CACHE_DIR is not None:
        assert any("Cannot cache" in m and "probe" in m for m in messages), messages
        assert any(w.filename == str(probe_file) for w in caught)


def test_a_leaf_kernel_keeps_the_settings_and_the_cache_and_cannot_allocate():
    """``jit_leaf`` (no reference counting) keeps the package's cache and numpy error
    model; a leaf that would allocate an array is refused when it compiles."""
    import numba
    import numpy as np

    from drake_snake import _jit
    from drake_snake.solvers.constraints import check_point_binds

    opts = check_point_binds.targetoptions
    assert opts["_nrt"] is False and opts["error_model"] == "numpy" and opts["nogil"]
    if _jit.CACHE_DIR is not None:
        assert isinstance(check_point_binds._cache, _jit._KernelCache)
    # odd check point 5: the midpoint of link 2, bound by rows of link 2 or of every link
    assert check_point_binds(2, 5) and check_point_binds(-1, 5) and not check_point_binds(1, 5)

    def fill(x, out):
        for i in range(out.shape[0]):
            out[i] = x / (i - 1.0)  # x / 0 is inf, no exception
        return out[0]

    def allocate(n):
        return np.zeros(n).sum()

    out = np.zeros(3)
    assert _jit._njit_leaf(fill)(2.0, out) == -2.0
    assert out[1] == np.inf and out[2] == 2.0
    with pytest.raises(numba.core.errors.TypingError):
        _jit._njit_leaf(allocate)(3)
