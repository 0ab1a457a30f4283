"""Names of a package loaded from its modules when first used (PEP 562).

A package ``__init__`` that imports every module it exports makes ``import pmmkit.X.y`` pay
for all of them: the analysis's statsmodels and scipy.stats for a table read back, every
record reader for a campaign read for its ship. With :func:`lazy_names` the package lists
which module defines each name, and a name's module is imported on its first use.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Iterable, Mapping

__all__ = ["lazy_names"]


def lazy_names(package: str, exports: Mapping[str, str], names: Iterable[str]):
    """``(__getattr__, __dir__)`` of a package whose names load on first use.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    exports : mapping
        Name -> the module of the package that defines it (relative: ``"table"``).
    names : iterable of str
        The package's ``__all__``.
    """
    listed = tuple(names)

    def __getattr__(name: str):
        if name not in exports:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f"{package}.{exports[name]}"), name)
        setattr(sys.modules[package], name, value)  # the next use is a plain attribute
        return value

    def __dir__():
        return sorted(set(vars(sys.modules[package])) | set(listed))

    return __getattr__, __dir__
