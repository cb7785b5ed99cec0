"""The compile settings and on-disk cache of every numba kernel of the package.

Kernels are compiled on first use and cached on disk. The cache lives in the
package's ``__pycache__/kernels-<hash>`` when that is writable, else under
``$NUMBA_CACHE_DIR`` or the user's cache directory (a read-only install still
caches). ``<hash>`` digests the source of every kernel module and the numba
version, and it is also each cache index's source stamp: any change to any kernel
source recompiles everything (numba alone would only notice a change to the file of
the function itself, keeping callers that inlined an edited callee stale).

The cache uses numba internals (``numba.core.caching``, ``numba.misc.appdirs``),
present in the numba versions that pyproject.toml allows. Under a numba without them
the kernels still run, compiled in every process (``CACHE_DIR`` is None) after one
line on stderr saying why; never from a stale cache.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numba
from numba.core import event as _event

try:
    from numba.core.caching import CompileResultCacheImpl, FunctionCache, _CacheLocator
    from numba.misc.appdirs import AppDirs
except ImportError as _exc:  # a numba beyond the tested range: no on-disk cache
    _NO_CACHE_REASON: str | None = (
        f"numba {numba.__version__} lacks the cache internals drake_snake uses ({_exc}); "
        "the kernels are compiled in every process"
    )
    CompileResultCacheImpl = FunctionCache = _CacheLocator = object
else:
    _NO_CACHE_REASON = None

__all__ = ["CACHE_DIR", "KERNEL_HASH", "announce_compile", "in_disk_cache", "jit", "jit_leaf"]

_PACKAGE = Path(__file__).resolve().parent
#: the marker of a module whose functions are kernels (this file's own import)
_MARKER = "from drake_snake._jit import"


def _kernel_sources():
    files = [p for p in sorted(_PACKAGE.rglob("*.py")) if "__pycache__" not in p.parts]
    return [p for p in files if p.name == "_jit.py" or _MARKER in p.read_text("utf-8")]


def _kernel_hash():
    h = hashlib.sha256(numba.__version__.encode())
    for p in _kernel_sources():
        h.update(p.relative_to(_PACKAGE).as_posix().encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


#: digest of every kernel source (and the numba version)
KERNEL_HASH = _kernel_hash()


def _writable_dir(path):
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".probe-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
        return True
    except OSError:
        return False


def _cache_dir():
    if _NO_CACHE_REASON is not None:
        print(f"drake_snake: {_NO_CACHE_REASON}", file=sys.stderr, flush=True)
        return None
    name = f"kernels-{KERNEL_HASH}"
    in_tree = _PACKAGE / "__pycache__"
    if _writable_dir(in_tree / name):
        # drop the kernels of earlier sources (best effort)
        for old in in_tree.glob("kernels-*"):
            if old.name != name:
                shutil.rmtree(old, ignore_errors=True)
        return in_tree / name
    user = (
        os.environ.get("NUMBA_CACHE_DIR")
        or AppDirs(appname="numba", appauthor=False).user_cache_dir
    )
    path = Path(user) / f"drake_snake-{name}"
    return path if _writable_dir(path) else None


#: where the compiled kernels are kept (None: nowhere writable, compile every run)
CACHE_DIR = _cache_dir()


class _KernelLocator(_CacheLocator):
    """Every kernel of the package in CACHE_DIR, stamped with KERNEL_HASH."""

    def __init__(self, py_func, py_file):
        self._py_file = py_file  # numba's own messages (e.g. "cannot cache") name it
        rel = Path(py_file).resolve().relative_to(_PACKAGE).with_suffix("")
        self._prefix = rel.as_posix().replace("/", ".")
        self._lineno = py_func.__code__.co_firstlineno

    def get_cache_path(self):
        return str(CACHE_DIR)

    def get_source_stamp(self):
        return KERNEL_HASH

    def get_disambiguator(self):
        # the module path keeps same-named kernels of different modules apart
        return f"{self._prefix}.{self._lineno}"

    @classmethod
    def from_function(cls, py_func, py_file):
        return cls(py_func, py_file)


class _KernelCacheImpl(CompileResultCacheImpl):
    _locator_classes = [_KernelLocator]


class _KernelCache(FunctionCache):
    _impl_class = _KernelCacheImpl


# error_model="numpy": a degenerate division yields inf/nan (never kept as the best q)
# instead of raising from inside a kernel
_njit = numba.njit(cache=False, fastmath=False, nogil=True, error_model="numpy")


def jit(fn: Callable[..., Any]) -> Any:
    """numba.njit with the package's settings and its hashed on-disk cache."""
    disp = _njit(fn)
    if CACHE_DIR is not None:
        disp._cache = _KernelCache(disp.py_func)
    return disp


# a kernel that allocates nothing needs no reference counting: compiled without it,
# its array arguments cost no atomic increments per call (a small helper called in
# the inner loops of a solve ran about 10x faster so)
_njit_leaf = numba.njit(cache=False, fastmath=False, nogil=True, error_model="numpy", _nrt=False)


def jit_leaf(fn: Callable[..., Any]) -> Any:
    """:func:`jit` for a kernel that allocates no array (no reference counting)."""
    disp = _njit_leaf(fn)
    if CACHE_DIR is not None:
        disp._cache = _KernelCache(disp.py_func)
    return disp


_announced = set()


def in_disk_cache(kernel: Any) -> bool:
    """Whether ``kernel`` has been compiled in this process or is in the on-disk cache."""
    if kernel.signatures:
        return True
    cache = getattr(kernel, "_cache", None)
    index = getattr(getattr(cache, "_cache_file", None), "_index_path", None)
    return index is not None and os.path.exists(index)


def announce_compile(kernel: Any, what: str) -> None:
    """Before the first call of an entry kernel in a process: one line on stderr when
    it is not in the on-disk cache yet (it is about to be compiled)."""
    if kernel in _announced:
        return
    _announced.add(kernel)
    if in_disk_cache(kernel):
        return
    where = f"cached in {CACHE_DIR}" if CACHE_DIR is not None else "no writable cache"
    print(
        f"drake_snake: compiling the {what} kernels once (one to three minutes; {where})",
        file=sys.stderr,
        flush=True,
    )
    _TIMER.start(kernel, what)


class _CompileTimer(_event.Listener):
    """Prints how long an announced kernel took to compile (its callees included) when
    its compilation ends."""

    def __init__(self):
        self._pending = {}
        self._registered = False

    def start(self, kernel, what):
        if not self._registered:
            _event.register("numba:compile", self)
            self._registered = True
        self._pending[id(kernel)] = (what, time.perf_counter())

    def on_start(self, event):
        pass

    def on_end(self, event):
        kernel = event.data.get("dispatcher")
        found = self._pending.pop(id(kernel), None)
        # a failed compile added no signature (numba's Event.is_failed is not reliable)
        if found is None or not kernel.signatures:
            return
        what, start = found
        print(
            f"drake_snake: compiled the {what} kernels in {time.perf_counter() - start:.0f} s",
            file=sys.stderr,
            flush=True,
        )


_TIMER = _CompileTimer()
