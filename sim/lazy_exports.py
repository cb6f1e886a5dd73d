"""A package's exported names, imported on first use (PEP 562).

``rosefly.sim`` and its ``scenario`` and ``missions`` packages export names from their modules without
importing them up front: importing the command line loads neither JSBSim nor the log libraries, and
the missions can import the scenario model without loading the scenario file format (which imports
the missions' tables).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["lazy_exports"]


def lazy_exports(package: str, exports: Mapping[str, str],
                 namespace: dict[str, Any]) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The package's ``__getattr__`` and ``__dir__``.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    exports : mapping of str to str
        Exported name -> the module below the package that defines it (``"logs.reader"``).
    namespace : dict
        The package's ``globals()``: a name, once imported, is bound there, so later lookups skip
        ``__getattr__``.
    """

    def __getattr__(name: str) -> Any:
        """Import an exported name's module on first use."""
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f"{package}.{module}"), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(exports))

    return __getattr__, __dir__
