"""The command line's shader debugging options: --printf, --printf-id, --assert, --check-finite,
--save-state and --resume, for `render` (all) and `check` (--printf, --printf-id).

`add_options` declares them, `before(args, lab)` readies the lab (the chosen invocations, a
snapshot to go on from), `after(args, lab)` prints what the frames reported to stderr, writes the
snapshot and gives the exit code: 1 when --assert or --check-finite found something.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path
from typing import Any, Callable

from ..base.errors import UsageError

__all__ = ["add_options", "before", "after", "in_process_only"]


def _ints(count: int) -> Callable[[str], tuple[int, ...]]:
    def parse(text: str) -> tuple[int, ...]:
        parts = re.split(r"\s*,\s*", text.strip())
        if len(parts) != count or not all(re.fullmatch(r"\d+", p) for p in parts):
            form = ",".join("XYZ"[:count])
            raise argparse.ArgumentTypeError(f"expected {form} (whole numbers of 0 or more), found '{text}'")
        return tuple(int(p) for p in parts)

    return parse


def add_options(p: argparse.ArgumentParser, render: bool = True) -> None:
    p.add_argument(
        "--printf",
        type=_ints(2),
        metavar="X,Y",
        help="print the printf calls of the fragment at pixel X,Y (gl_FragCoord: row 0 at the bottom) to stderr; "
        'the program includes "shaderlab/debug.glsl"',
    )
    p.add_argument(
        "--printf-id",
        type=_ints(3),
        metavar="X,Y,Z",
        help="print the printf calls of this compute invocation only (default: every one, up to 256 records)",
    )
    if not render:
        return
    p.add_argument("--assert", dest="check_asserts", action="store_true", help="exit 1 when any assert() failed")
    p.add_argument(
        "--check-finite", action="store_true", help="after the last frame, exit 1 when a float target holds NaN or Inf"
    )
    p.add_argument("--save-state", metavar="FILE.npz", help="after the last frame, save every target and the clock")
    p.add_argument("--resume", metavar="FILE.npz", help="go on from a state saved by --save-state")


def in_process_only(args: Any) -> str | None:
    """The first option given that needs the frames rendered in this process, or None."""
    for flag, value in (
        ("--printf", args.printf),
        ("--printf-id", args.printf_id),
        ("--assert", getattr(args, "check_asserts", False)),
        ("--check-finite", getattr(args, "check_finite", False)),
        ("--save-state", getattr(args, "save_state", None)),
        ("--resume", getattr(args, "resume", None)),
    ):
        if value:
            return flag
    return None


def _given(args: Any, flag: str) -> bool:
    return bool(getattr(args, {"--assert": "check_asserts"}.get(flag, flag[2:].replace("-", "_")), None))


def before(args: Any, lab: Any) -> None:
    state = getattr(args, "save_state", None)
    if state and not Path(state).parent.is_dir():  # found out before the frames, not after them
        raise UsageError(f"--save-state {state}: folder '{Path(state).parent}' does not exist")
    if args.printf is not None:
        x, y = args.printf
        w, h = lab.size
        if x >= w or y >= h:
            raise UsageError(f"--printf {x},{y}: outside the {w}x{h} picture (0,0 to {w - 1},{h - 1})")
    lab.printf_choose(pixel=args.printf, invocation=args.printf_id)
    asked = [flag for flag in ("--printf", "--printf-id", "--assert") if _given(args, flag)]
    if asked and not any(p.debug for p in lab.plan.passes):
        print(
            f'note: {", ".join(asked)}: no program of this scene calls printf or assert with #include "shaderlab/debug.glsl"',
            file=sys.stderr,
        )
    if getattr(args, "resume", None):
        from ..lab.snapshot import load_snapshot

        if isinstance(args.frames, tuple) or args.replay:
            flag = "--replay" if args.replay else f"--frames {args.frames[0]}:{args.frames[1] or ''}"
            raise UsageError(
                f"--resume: the saved state sets the first frame; leave out {flag} (--frames N adds N frames)"
            )

        lab.restore(load_snapshot(args.resume), source=f"--resume {args.resume}")


def after(args: Any, lab: Any) -> int:
    """Report to stderr; the exit code the options ask for (0 or 1)."""
    code = 0
    if args.printf is not None or args.printf_id is not None:
        for line in lab.printf_lines():
            print(line, file=sys.stderr)
    if getattr(args, "check_asserts", False):
        lines = lab.assert_lines()
        for line in lines:
            print(line, file=sys.stderr)
        code = 1 if lines else code
    if getattr(args, "check_finite", False):
        problems = lab.check_finite()
        for problem in problems:
            print(problem.text(), file=sys.stderr)
        code = 1 if problems else code
    if getattr(args, "save_state", None):
        from ..lab.snapshot import save_snapshot

        save_snapshot(lab.snapshot(), args.save_state)
    return code
