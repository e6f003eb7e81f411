"""Reference pages generated from the code: the scenario schema and the CLI parsers.

The documentation build (``docs/conf.py``) writes these into ``docs/_generated/``, so
nothing the code already knows is listed by hand: :func:`scenario_reference` reads
:data:`granwaves.model.schema.SCHEMA`, :func:`cli_reference` builds every command's
argparse parser exactly as :func:`granwaves.cli.main` does and walks its actions.
"""

from __future__ import annotations

import argparse
import importlib
from typing import Any

from granwaves.cli import COMMANDS, _top_parser
from granwaves.model.schema import SCHEMA


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _kind(default: Any) -> str:
    return {bool: "true / false", int: "integer", float: "number", str: "string"}[type(default)]


def _literal(value: Any) -> str:
    if isinstance(value, bool):
        return "`true`" if value else "`false`"
    if isinstance(value, str):
        return f'`"{value}"`'
    return f"`{value:g}`" if isinstance(value, float) else f"`{value}`"


def scenario_reference() -> str:
    """Markdown: one table per section, every key with default, unit, allowed values."""

    lines: list[str] = []
    for section, table in SCHEMA.items():
        lines += [
            f"## `[{section}]`",
            "",
            "| key | default | unit | allowed values | meaning |",
            "|---|---|---|---|---|",
        ]
        for name, key in table.items():
            allowed = (
                ", ".join(_literal(c) for c in key.choices) if key.choices else _kind(key.default)
            )
            lines.append(
                f"| `{section}.{name}` | {_literal(key.default)} | {_cell(key.unit) or '–'} "
                f"| {allowed} | {_cell(key.meaning)} |"
            )
        lines.append("")
    return "\n".join(lines)


def command_parser(name: str) -> argparse.ArgumentParser:
    """The parser of ``granwaves NAME``, built as the command line builds it."""

    parser = argparse.ArgumentParser(prog=f"granwaves {name}", description=COMMANDS[name])
    importlib.import_module(f"granwaves.commands.{name}").add_arguments(parser)
    return parser


def _arguments_table(parser: argparse.ArgumentParser) -> list[str]:
    rows = []
    for action in parser._actions:
        if action.help == argparse.SUPPRESS or isinstance(
            action, (argparse._HelpAction, argparse._SubParsersAction)
        ):
            continue
        if action.option_strings:
            flag = ", ".join(action.option_strings)
            if action.nargs != 0:
                flag += f" {action.metavar or action.dest.upper()}"
        else:
            flag = action.metavar or action.dest
        default = action.default
        shown = "" if default in (None, False, [], argparse.SUPPRESS) else f"`{default}`"
        choices = ", ".join(f"`{c}`" for c in action.choices) if action.choices else ""
        rows.append(f"| `{_cell(flag)}` | {_cell(action.help or '')} | {shown} | {choices} |")
    if not rows:
        return []
    return ["| argument | meaning | default | choices |", "|---|---|---|---|", *rows, ""]


def _parser_section(parser: argparse.ArgumentParser, level: int) -> list[str]:
    lines = [
        f"{'#' * level} `{parser.prog}`",
        "",
        _cell(parser.description or ""),
        "",
        "```text",
        parser.format_usage().strip(),
        "```",
        "",
        *_arguments_table(parser),
    ]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                lines += _parser_section(sub, level + 1)
    return lines


def cli_reference() -> str:
    """Markdown: the top-level flags, then every command's usage and arguments."""

    top = _top_parser()
    lines = ["## `granwaves`", "", "```text", top.format_usage().strip(), "```", ""]
    lines += _arguments_table(top)
    lines += ["| command | does |", "|---|---|"]
    lines += [f"| [`{n}`](#granwaves-{n}) | {_cell(h)} |" for n, h in COMMANDS.items()]
    lines.append("")
    for name in COMMANDS:
        lines += _parser_section(command_parser(name), 2)
    return "\n".join(lines)
