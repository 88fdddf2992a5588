"""The `shaderlab` command line: `main(argv)` runs it, `run()` is the program (`python -m shaderlab`,
the console script), `build_parser()` is its parser (the docs' command reference)."""

from .main import main, run
from .parser import build_parser

__all__ = ["main", "run", "build_parser"]
