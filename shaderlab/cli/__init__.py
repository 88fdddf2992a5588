"""The `shaderlab` command line: `main(argv)` runs it, `build_parser()` is its parser (the docs' command reference)."""

from .main import main
from .parser import build_parser

__all__ = ["main", "build_parser"]
