"""Re-exports of a package imported on first use (PEP 562).

A package ``__init__.py`` lists its re-exports as ordinary ``from him.x.y import Name`` statements
inside ``if TYPE_CHECKING:``, which type checkers and editors read as they are, and ends with::

    __getattr__, __dir__ = attach(__name__, __file__)

At run time :func:`attach` reads those statements from the file's own syntax tree: ``him.emg.Segmenter``
imports :mod:`him.emg.segmentation` when it is first looked up, not when :mod:`him.emg` is imported. So
importing one light module of a package (``him.emg.features``) no longer loads every module of the
package, and the ``him`` command builds its parser without loading scikit-learn, h5py or matplotlib.
A package's submodules resolve as attributes too (``him.emg.segmentation`` after ``import him.emg``), as
they did when the package imported them all.
"""

from __future__ import annotations

import ast
import importlib
import importlib.util
import sys
from collections.abc import Callable
from pathlib import Path

__all__ = ["attach", "lazy_names"]


def lazy_names(init_file: str | Path) -> dict[str, tuple[str, str]]:
    """``{exported name: (module, name in that module)}`` from the ``if TYPE_CHECKING:`` imports."""
    tree = ast.parse(Path(init_file).read_text(encoding="utf-8"), filename=str(init_file))
    where: dict[str, tuple[str, str]] = {}
    for node in tree.body:
        test = getattr(node, "test", None)
        if not (isinstance(node, ast.If) and isinstance(test, ast.Name) and test.id == "TYPE_CHECKING"):
            continue
        for stmt in node.body:
            if not isinstance(stmt, ast.ImportFrom) or stmt.level or stmt.module is None:
                raise SyntaxError(f"{init_file}:{stmt.lineno}: only 'from package.module import name' here")
            for alias in stmt.names:
                where[alias.asname or alias.name] = (stmt.module, alias.name)
    return where


def attach(package: str, init_file: str) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """The module-level ``__getattr__`` and ``__dir__`` of ``package`` (see the module docstring)."""
    where = lazy_names(init_file)
    namespace = vars(sys.modules[package])

    def __getattr__(name: str) -> object:
        if name in where:
            module, original = where[name]
            value = getattr(importlib.import_module(module), original)
        elif not name.startswith("__") and importlib.util.find_spec(f"{package}.{name}") is not None:
            value = importlib.import_module(f"{package}.{name}")
        else:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(where))

    return __getattr__, __dir__
