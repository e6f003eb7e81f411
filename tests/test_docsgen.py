"""The generated references: every scenario key and every command-line flag, from the code."""

from __future__ import annotations

import argparse
import tomllib
from pathlib import Path

from granwaves import docsgen
from granwaves.cli import COMMANDS
from granwaves.model import schema

TUBE = Path(__file__).resolve().parent.parent / "workflows" / "tube.toml"


def test_schema_gives_every_key_a_meaning_and_derives_defaults_and_choices():
    for section, table in schema.SCHEMA.items():
        for name, key in table.items():
            assert key.meaning.strip(), f"{section}.{name} has no meaning"
            assert schema.DEFAULTS[section][name] == key.default
            if key.choices:
                assert key.default in key.choices
                assert schema.CHOICES[f"{section}.{name}"] == key.choices
    assert set(schema.CHOICES) == {
        f"{s}.{n}" for s, t in schema.SCHEMA.items() for n, k in t.items() if k.choices
    }
    # workflows/tube.toml writes the paper's tube key by key: the defaults are that tube
    written = tomllib.loads(TUBE.read_text())
    for section, table in written.items():
        for name, value in table.items():
            assert schema.DEFAULTS[section][name] == value, f"{section}.{name}"


def test_scenario_reference_lists_every_key_with_default_and_unit():
    text = docsgen.scenario_reference()
    rows = {line.split("|")[1].strip(): line for line in text.splitlines() if "| `" in line}
    for section, table in schema.SCHEMA.items():
        for name, key in table.items():
            row = rows[f"`{section}.{name}`"]
            cells = [c.strip() for c in row.split("|")[1:-1]]
            assert cells[2] == (key.unit or "–")
            quoted = [f'`"{c}"`' if isinstance(c, str) else f"`{c}`" for c in key.choices]
            assert all(q in cells[3] for q in quoted)  # names, or geometry.dimension's 2, 3
    assert "| `run.dt` | `5e-05` | s |" in text
    assert "| `contact.kn` | `1e+06` | dyn/cm^1.5 |" in text


def test_cli_reference_lists_every_command_and_flag():
    text = docsgen.cli_reference()
    for name in COMMANDS:
        assert f"## `granwaves {name}`" in text
        parser = docsgen.command_parser(name)
        for action in parser._actions:
            if action.help == argparse.SUPPRESS or isinstance(
                action, (argparse._HelpAction, argparse._SubParsersAction)
            ):
                continue
            for flag in action.option_strings:
                assert flag in text, f"granwaves {name} {flag}"
    for sub in ("dispersion", "tube-dispersion", "continuum", "tube", "hopper"):
        assert f"### `granwaves theory {sub}`" in text
    assert "--task" not in text  # hidden flags stay hidden
