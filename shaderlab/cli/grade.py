"""`shaderlab grade`: a folder of submissions rendered against a reference scene, with a rubric."""

from __future__ import annotations

import argparse
from pathlib import Path

from .options import jobs_option, output_option, quiet_option, timeout_option
from .output import check_output

__all__ = ["add_parsers"]


def add_parsers(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("grade", help="render a folder of submissions against a reference scene; grades.csv, index.html")
    p.add_argument("submissions", metavar="SUBMISSIONS", help="a folder of .glsl files and scene folders")
    p.add_argument("--reference", required=True, metavar="SCENE", help="the reference scene or shader")
    p.add_argument("--rubric", metavar="FILE.toml", help="the checks (default: one at the reference's size, 30 dB)")
    output_option(p, "the folder for grades.csv and index.html", metavar="DIR", required=True)
    timeout_option(
        p, "kill a submission that renders longer than this (default 30)", dest="per_submission", default=30.0
    )
    jobs_option(p, "grade N submissions at a time")
    p.add_argument(
        "--farm", metavar="ADDRESS", help="render on the Ray farm: 'ray', HOST:PORT or ray://HOST:PORT (docs/farm.md)"
    )
    quiet_option(p)
    p.set_defaults(run=cmd_grade)


def cmd_grade(args: argparse.Namespace) -> int:
    from ..apps.grade import grade
    from ..base.paths import display_path

    check_output(args.output, folder=True, example="grades")
    grades = grade(
        args.submissions,
        args.reference,
        args.output,
        rubric=args.rubric,
        timeout=args.per_submission,
        jobs=args.jobs,
        farm=args.farm,
        log=(lambda line: None) if args.quiet else None,
    )
    if not args.quiet:
        print(f"wrote {display_path(Path(args.output) / 'grades.csv')} and index.html ({len(grades)} submissions)")
    return 0
