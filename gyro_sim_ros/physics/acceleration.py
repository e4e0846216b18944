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
