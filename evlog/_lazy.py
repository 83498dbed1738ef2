"""A package whose public names are each imported from their module at first use.

Why evlog's packages load lazily: docs/architecture.md#start-up.
"""

from __future__ import annotations

import importlib
import sys
import types
from collections.abc import Mapping, Sequence

__all__ = ["export_lazily"]


def export_lazily(package: str, modules: Mapping[str, Sequence[str]]) -> None:
    """Make ``package`` export ``modules``' names, each imported at its first use.

    ``modules`` maps each module (relative to the package) to the names it exports.
    The first use of a name imports its module alone and binds the name in the
    package; a name the package does not export raises :class:`AttributeError`, as
    ``from package import submodule`` expects. A name spelled as a module of the
    package (``evlog.recording.frames``, the function of ``frames.py``) stays the
    name it exports once that module is imported, as a package that imports every
    module gives it: the import system's binding of the module is replaced by the name.
    The module's class is set as Python's data model allows for attribute access
    beyond ``__getattr__`` (PEP 562 covers reading, not this binding).
    """
    where = {name: f"{package}.{module}" for module, names in modules.items() for name in names}

    class LazyPackage(types.ModuleType):
        def __getattr__(self, name: str) -> object:
            if name not in where:
                raise AttributeError(f"module {package!r} has no attribute {name!r}")
            value = getattr(importlib.import_module(where[name]), name)
            setattr(self, name, value)
            return value

        def __setattr__(self, name: str, value: object) -> None:
            submodule = (
                isinstance(value, types.ModuleType) and value.__name__ == f"{package}.{name}"
            )
            if submodule and name in where:  # the import system binding it: the name stays
                value = getattr(importlib.import_module(where[name]), name)
            super().__setattr__(name, value)

        def __dir__(self) -> list[str]:
            return sorted({*vars(self), *where})

    sys.modules[package].__class__ = LazyPackage
