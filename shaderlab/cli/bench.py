"""`shaderlab bench`: milliseconds per frame of a scene, and of each pass."""

from __future__ import annotations

import argparse

from .options import frames_option, json_option, lab_options, open_lab, production_options, scene_options, warmup_option

__all__ = ["add_parsers"]


def add_parsers(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("bench", help="milliseconds per frame of a scene (median, min, max)")
    scene_options(p)
    production_options(p)
    frames_option(p, "timed frames (default 30)", default=30)
    warmup_option(p, "untimed frames first (default 3)", default=3)
    json_option(p)
    p.add_argument("--passes", action="store_true", help="GPU time of each pass (timer queries) and its share")
    p.set_defaults(run=cmd_bench)


def cmd_bench(args: argparse.Namespace) -> int:
    import json

    from ..apps.bench import bench_lab, summary

    with open_lab(lab_options(args)) as lab:
        result = summary(bench_lab(lab, args.frames, args.warmup))
        result.update(scene=lab.scene.name, size="x".join(map(str, lab.size)), renderer=lab.ctx.info["GL_RENDERER"])
        if args.passes:
            from ..apps.bench import bench_passes, pass_table

            result["passes"] = pass_table(lab, bench_passes(lab, args.frames, 0))
    if args.json:
        print(json.dumps(result))
        return 0
    print(
        f"{result['scene']} {result['size']}: median {result['median_ms']:.2f} ms, min {result['min_ms']:.2f}, "
        f"max {result['max_ms']:.2f} over {result['frames']} frames ({result['renderer']})"
    )
    if args.passes:
        rows = result["passes"]
        width = max([len(f"{r['index']}. {r['kind']} {r['program']}") for r in rows] + [4])
        print(f"{'pass':<{width}}  {'writes':<12} {'GPU ms':>8} {'share':>7}")
        for r in rows:
            name = f"{r['index']}. {r['kind']} {r['program']}"
            print(f"{name:<{width}}  {r['writes']:<12} {r['median_ms']:8.3f} {100 * r['share']:6.1f}%")
        total = sum(r["median_ms"] for r in rows)
        print(f"{'all timed passes':<{width}}  {'':<12} {total:8.3f} {100.0 if rows else 0:6.1f}%")
        print("(medians of GL_TIME_ELAPSED timer queries; `once` passes ran before timing and are not listed)")
    return 0
