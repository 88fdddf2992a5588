"""The argument parser of every command, built from the command modules, with one-line errors that suggest a fix.

A command line is parsed by a parser holding only its command's module (`build_parser(command)`),
so `shaderlab render` imports none of the other commands' modules and builds none of their options.
"""

from __future__ import annotations

import argparse
import re
from importlib import import_module
from typing import Any, Iterable, NoReturn

from ..base.errors import UsageError, closest

__all__ = ["Parser", "build_parser", "COMMANDS", "COMMAND_MODULES"]

# the modules of this package that add commands, in the order `shaderlab --help` lists them
COMMAND_MODULES = ("render", "live", "info", "bench", "sweep", "compare", "scenes", "grade")
# each command and the module that adds it
COMMANDS = {
    "render": "render",
    "live": "live",
    "watch": "live",
    "list": "info",
    "info": "info",
    "check": "info",
    "bench": "bench",
    "sweep": "sweep",
    "gallery": "sweep",
    "compare": "compare",
    "new": "scenes",
    "import": "scenes",
    "export": "scenes",
    "grade": "grade",
}


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (a UsageError) naming the flag and, for a slip, the fix.

    A value that starts with '-' (`--size -5x10`, `--mouse -3,4`) is taken as the value of the
    option before it, so its validator refuses it with the expected form instead of argparse
    reading it as an unknown option.
    """

    def parse_known_args(self, args: Iterable[str] | None = None, namespace: Any = None) -> tuple[Any, list[str]]:
        if args is not None:
            args = self._join_dash_values(list(args))
        namespace, extras = super().parse_known_args(args, namespace)
        unknown = [a for a in extras if a.startswith("-") and a != "-" and not _is_number(a)]
        if unknown:
            self.error(f"unknown option '{unknown[0]}'{self._option_hint(unknown[0])}")
        return namespace, extras

    def _join_dash_values(self, args: list[str]) -> list[str]:
        joined: list[str] = []
        i = 0
        while i < len(args):
            token = args[i]
            action = self._option_string_actions.get(token)
            following = args[i + 1] if i + 1 < len(args) else None
            if (
                action is not None
                and action.nargs is None
                and following is not None
                and following.startswith("-")
                and following != "-"
                and not following.startswith("--")
                and following[:2] not in self._option_string_actions
            ):
                # argparse reads `--long=VALUE` and `-sVALUE` (for a short option, `=` would be part of the value)
                joined.append(f"{token}={following}" if token.startswith("--") else token + following)
                i += 2
                continue
            if token == "--":
                joined.extend(args[i:])
                break
            joined.append(token)
            i += 1
        return joined

    def _option_hint(self, word: str) -> str:
        name = word.partition("=")[0]
        return closest(name, [s for s in self._option_string_actions if s.startswith("-")])

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{self.prog}: {_explain(message, self)}")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _explain(message: str, parser: argparse.ArgumentParser) -> str:
    """argparse's message with the fix a new user needs: the closest choice, the form a value takes."""
    m = re.fullmatch(r"argument (\S+): invalid choice: '(.*?)' \(choose from (.*)\)", message)
    if m:
        flag, word, listed = m.groups()
        choices = re.findall(r"'([^']*)'", listed)
        return f"argument {flag}: invalid choice: '{word}'{closest(word, choices)}; choose from {', '.join(choices)}"
    m = re.fullmatch(r"argument (\S+?)(?:/\S+)?: expected one argument", message)
    if m:
        action = next((a for a in parser._actions if m.group(1) in a.option_strings), None)
        form = action.metavar if action is not None and action.metavar else "VALUE"
        return f"argument {m.group(1)}: expected a value, as in {m.group(1)} {form}"
    m = re.fullmatch(r"the following arguments are required: (.*)", message)
    if m:
        optional = {a.metavar or a.dest for a in parser._actions if a.nargs in ("*", "?")}
        names = [n for n in m.group(1).split(", ") if n not in optional] or m.group(1).split(", ")
        return f"missing {', '.join(names)}; see `{parser.prog} --help`"
    return message


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The `shaderlab` parser with every command (the docs' command reference, `shaderlab --help`),
    or, for one of COMMANDS, with only the commands its module adds (what `main` parses it with)."""
    from ..base.version import __version__

    parser = Parser(prog="shaderlab", description="A hot-reloading GLSL shader lab.")
    parser.add_argument("--debug", action="store_true", help="show Python tracebacks")
    parser.add_argument("--version", action="version", version=f"shaderlab {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for name in (COMMANDS[command],) if command in COMMANDS else COMMAND_MODULES:
        import_module(f".{name}", __package__).add_parsers(sub)
    return parser
