"""The version of shaderlab (the one place it is written; setup.cfg and the CLI read it here)."""

__version__ = "0.2.0"
