"""Help texts: every command has a description and an example, every argument a help
text, every option that takes a value says its default (or that it is required)."""

from __future__ import annotations

import argparse

import pytest

from cosim_formation.cli import COMMANDS, command_parser, main

FLAGS = (argparse._StoreTrueAction, argparse._StoreFalseAction, argparse._HelpAction,
         argparse._VersionAction, argparse._CountAction)


def _parsers(parser: argparse.ArgumentParser, path: str):
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub, child in action.choices.items():
                yield from _parsers(child, f"{path} {sub}")


def _problems(path: str, parser: argparse.ArgumentParser) -> list[str]:
    problems = []
    if not parser.description:
        problems.append(f"{path}: no description")
    if "example" not in (parser.epilog or "").lower():
        problems.append(f"{path}: no example")
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction | argparse._HelpAction):
            continue
        name = "/".join(action.option_strings) or action.dest
        if not action.help:
            problems.append(f"{path} {name}: no help")
        elif (action.option_strings and not isinstance(action, FLAGS)
              and not action.required and "default" not in action.help.lower()):
            problems.append(f"{path} {name}: help does not say the default")
    return problems


@pytest.mark.parametrize("command", list(COMMANDS))
def test_help_of_every_command(command):
    problems = []
    for path, parser in _parsers(command_parser(command), command):
        problems += _problems(path, parser)
    assert problems == []


@pytest.mark.parametrize("command", list(COMMANDS))
def test_help_prints(command, capsys):
    with pytest.raises(SystemExit) as exit_:
        main([command, "--help"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    assert "example" in out.lower() and f"cosim-formation {command}" in out


@pytest.mark.parametrize("action", ["info", "validate", "simulate"])
def test_fmu_actions_have_their_own_help(action, capsys):
    with pytest.raises(SystemExit):
        main(["fmu", action, "--help"])
    out = capsys.readouterr().out
    assert f"cosim-formation fmu {action} " in out.split("examples:")[1]
    assert "PATH" in out and "the FMU file" in out
