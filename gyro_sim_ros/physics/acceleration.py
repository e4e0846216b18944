"""Optional numba acceleration: which kernel module a hot path uses.

Every numba kernel has a numpy twin that stays the reference; the kernels are
used when numba imports and ``GYRO_SIM_NO_NUMBA`` is not 1/true/yes. Kernel
modules are imported lazily, on first use, so importing the package stays cheap.
"""

from __future__ import annotations

import importlib
import os
from types import ModuleType


def numba_disabled() -> bool:
    """True when ``GYRO_SIM_NO_NUMBA`` asks for the numpy paths."""
    return os.environ.get("GYRO_SIM_NO_NUMBA", "").strip().lower() in ("1", "true", "yes")


def resolve_kernels(cached: ModuleType | bool | None, module_name: str,
                    use_numba: bool | None = None) -> tuple[ModuleType | bool, ModuleType | bool | None]:
    """(module to use or False for numpy, new cached value) for ``module_name``.

    ``use_numba`` None is the default choice, resolved once and cached by the caller
    (``cached`` None: not resolved yet); True forces the kernels (ImportError if
    numba is missing), False the numpy path.
    """
    if use_numba is None:
        if cached is None:
            cached = False
            if not numba_disabled():
                try:
                    cached = importlib.import_module(module_name)
                except ImportError:
                    pass
        return cached, cached
    if not use_numba:
        return False, cached
    return importlib.import_module(module_name), cached


def refresh_stale_caches(module_name: str, dispatchers: list, dependencies: list[str]) -> bool:
    """Flush the on-disk numba cache of ``dispatchers`` when a file in ``dependencies`` changed.

    Numba's cache (``cache=True``) follows a function's own source file only: machine code
    that compiled in functions or constants of another file stays in use after that file
    changes. Kernel modules call this at import with the files they take code or constants
    from; a stamp of those files is kept beside the cache (``<module>.deps``) and, when it
    differs, every dispatcher is flushed (recompiled on its first call). Returns True if so.
    """
    try:
        stamp = ";".join(f"{os.path.basename(path)}:{os.stat(path).st_mtime_ns}:{os.stat(path).st_size}"
                         for path in dependencies)
    except OSError:
        return False
    folder = dispatchers[0].stats.cache_path if dispatchers else None
    if folder is None:
        return False
    marker = os.path.join(folder, f"{module_name}.deps")
    try:
        with open(marker, encoding="utf-8") as handle:
            if handle.read() == stamp:
                return False
    except OSError:
        pass
    for dispatcher in dispatchers:
        dispatcher.recompile()               # nothing compiled yet: drops the cached overloads
    try:
        os.makedirs(folder, exist_ok=True)
        with open(marker, "w", encoding="utf-8") as handle:
            handle.write(stamp)
    except OSError:
        pass
    return True
