"""Modules imported on first use: `from ..base.lazy import numpy as np` costs nothing until the first
`np.something` runs, so a command whose path never touches numpy (a plain PNG render) never loads
it (numpy alone is a third of a one-PNG process's start-up).

For type checkers the importing module says `if TYPE_CHECKING: import numpy as np`, so annotations
and checks see the real module.
"""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import Any

__all__ = ["LazyModule", "numpy"]


class LazyModule:
    """Stands for the module `name`; the first attribute read imports it and keeps its names here,
    so later reads are plain attribute reads."""

    def __init__(self, name: str):
        self.__dict__["_lazy_name"] = name

    def _load(self) -> ModuleType:
        module = importlib.import_module(self.__dict__["_lazy_name"])
        self.__dict__.update(vars(module))
        return module

    def __getattr__(self, attr: str) -> Any:
        return getattr(self._load(), attr)

    def __repr__(self) -> str:
        return f"<lazy module {self.__dict__['_lazy_name']!r}>"


numpy: Any = LazyModule("numpy")
