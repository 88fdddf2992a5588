"""mkdocs hooks: pages generated from the code at build time, so they cannot drift from it.

A page that holds the line `<!-- generated: cli -->` gets the command line reference there, built
from the argparse parser of `shaderlab`'s command line; `<!-- generated: uniforms -->` gets the
table of built-in uniforms from `shaderlab.base.uniforms.BUILTINS`.

The parser is found through a builder function (`build_parser`, else the older `_parser`) in
`shaderlab.cli` or any module of that package, so the reference keeps working when the command
line moves between modules.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
from typing import Any, Callable

PARSER_BUILDERS = ("build_parser", "_parser")
MARKERS = {"cli": "<!-- generated: cli -->", "uniforms": "<!-- generated: uniforms -->"}


def _cell(text: object) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ").strip()


def find_parser_builder() -> Callable[[], argparse.ArgumentParser]:
    package = importlib.import_module("shaderlab.cli")
    modules = [package]
    for info in pkgutil.iter_modules(package.__path__, package.__name__ + "."):
        modules.append(importlib.import_module(info.name))
    for name in PARSER_BUILDERS:
        for module in modules:
            builder = getattr(module, name, None)
            if callable(builder):
                return builder
    searched = ", ".join(m.__name__ for m in modules)
    raise RuntimeError(f"no parser builder ({' or '.join(PARSER_BUILDERS)}) found in {searched}")


def _subcommands(parser: argparse.ArgumentParser) -> list[tuple[str, str, argparse.ArgumentParser]]:
    found = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {choice.dest: choice.help for choice in action._choices_actions}
            for name, sub in action.choices.items():
                found.append((name, helps.get(name) or sub.description or "", sub))
    return found


def _option_names(action: argparse.Action) -> str:
    if not action.option_strings:
        return f"`{action.metavar or action.dest}`"
    metavar = ""
    if action.nargs != 0:
        formatter = argparse.HelpFormatter("shaderlab")
        metavar = " " + formatter._format_args(action, action.dest.upper())
    return ", ".join(f"`{flag}{metavar}`" for flag in action.option_strings)


def _help_text(action: argparse.Action) -> str:
    if action.help is None or action.help == argparse.SUPPRESS:
        return ""
    params: dict[str, Any] = dict(vars(action), prog="shaderlab")
    for key, value in list(params.items()):
        if value is argparse.SUPPRESS:
            del params[key]
    if params.get("choices") is not None:
        params["choices"] = ", ".join(map(str, params["choices"]))
    try:
        return action.help % params
    except (KeyError, TypeError, ValueError):
        return action.help


def _options_table(parser: argparse.ArgumentParser) -> list[str]:
    rows = []
    for action in parser._actions:
        if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
            continue
        if action.help == argparse.SUPPRESS:
            continue
        text = _help_text(action)
        if action.choices is not None and "choices" not in (action.help or ""):
            text += f" (one of: {', '.join(map(str, action.choices))})"
        rows.append(f"| {_option_names(action)} | {_cell(text)} |")
    if not rows:
        return ["No options."]
    return ["| argument | meaning |", "| --- | --- |", *rows]


def cli_reference() -> str:
    parser = find_parser_builder()()
    lines = [
        "Generated from the command line's parser when this site is built.",
        "",
        "```",
        parser.format_usage().strip(),
        "```",
        "",
        "## Global options",
        "",
        *_options_table(parser),
    ]
    for name, summary, sub in _subcommands(parser):
        lines += ["", f"## {name}", ""]
        if summary:
            lines += [_cell(summary), ""]
        lines += ["```", sub.format_usage().strip(), "```", ""]
        if sub.description and sub.description != summary:
            lines += [sub.description.strip(), ""]
        lines += _options_table(sub)
        if sub.epilog:
            lines += ["", sub.epilog.strip()]
    return "\n".join(lines) + "\n"


def uniforms_table() -> str:
    from shaderlab.base import uniforms

    lines = ["| uniform | GLSL type | pass kinds | declared by shaderlab | value |", "| --- | --- | --- | --- | --- |"]
    for u in uniforms.BUILTINS:
        glsl_type = f"{u.glsl_type}[{u.array}]" if u.array else u.glsl_type
        kinds = ", ".join(u.kinds) if u.kinds else "(vertex stage)"
        declared = "yes" if u.declare else "no: set when the file declares it"
        source = "per frame" if u.value is not None else "per pass"
        doc = f"{u.doc} ({source})" if u.doc else source
        lines.append(f"| `{u.name}` | `{glsl_type}` | {kinds} | {declared} | {_cell(doc)} |")
    return "\n".join(lines) + "\n"


GENERATORS: dict[str, Callable[[], str]] = {"cli": cli_reference, "uniforms": uniforms_table}


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    for name, marker in MARKERS.items():
        if marker in markdown:
            markdown = markdown.replace(marker, GENERATORS[name]())
    return markdown
