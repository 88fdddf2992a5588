"""Run the lesson notebooks in docs/notebooks/ top to bottom and save them with their outputs.

    .venv/bin/python tools/run_notebooks.py                 # all of them, in place
    .venv/bin/python tools/run_notebooks.py 01_sphere_tracing_smooth_min

Each runs in a fresh kernel from a temporary working folder (the notebooks write nothing into the
repository); a cell that raises stops that notebook with its traceback and leaves the file as it was.
Needs the `test` or `notebook` extra (nbclient, ipykernel, matplotlib).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

NOTEBOOKS = Path(__file__).resolve().parent.parent / "docs" / "notebooks"


def run(path: Path, timeout: int = 300):
    """The notebook at `path` executed in a fresh kernel (a nbformat node; the file is not written)."""
    import nbformat
    from nbclient import NotebookClient

    nb = nbformat.read(path, as_version=4)
    with tempfile.TemporaryDirectory() as folder:
        NotebookClient(nb, timeout=timeout, kernel_name="python3", resources={"metadata": {"path": folder}}).execute()
    return nb


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="notebook names (default: all in docs/notebooks)")
    args = parser.parse_args()
    import nbformat

    paths = [NOTEBOOKS / f"{n.removesuffix('.ipynb')}.ipynb" for n in args.names] or sorted(NOTEBOOKS.glob("*.ipynb"))
    for path in paths:
        start = time.perf_counter()
        nb = run(path)
        for cell in nb.cells:  # keep the files small and stable: no per-run ids in the metadata
            cell.get("metadata", {}).pop("execution", None)
        nbformat.write(nb, path)
        print(f"{path.name}: {time.perf_counter() - start:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
