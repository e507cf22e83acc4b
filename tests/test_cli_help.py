"""Every subcommand's ``--help`` lists each of its arguments with a description.

The arguments are read from the parser itself (argparse introspection), so a new option
without a help text fails here without editing this test.
"""

from __future__ import annotations

import argparse
import re

import pytest

from impctl import cli


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = cli.build_parser()
    (action,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return dict(action.choices)


def _documented_actions(parser: argparse.ArgumentParser):
    return [a for a in parser._actions if not isinstance(a, argparse._HelpAction)]


def test_every_subcommand_has_a_summary():
    parser = cli.build_parser()
    (action,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    summaries = {choice.dest: choice.help for choice in action._choices_actions}
    assert set(summaries) == set(_subparsers())
    assert all(text and len(text.split()) >= 3 for text in summaries.values()), summaries


@pytest.mark.parametrize("command", sorted(_subparsers()))
def test_help_lists_each_option_with_a_description(command, capsys):
    parser = _subparsers()[command]
    actions = _documented_actions(parser)
    assert cli.main([command, "--help"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("usage: impctl " + command)
    for action in actions:
        assert action.help and action.help != argparse.SUPPRESS, f"{command}: {action.dest} has no help"
        assert len(action.help.split()) >= 3, f"{command}: {action.dest}: help {action.help!r} says too little"
        # the option (or positional) appears in --help followed by its description
        name = action.option_strings[-1] if action.option_strings else (action.metavar or action.dest)
        first_words = " ".join(action.help.split()[:3])
        pattern = re.escape(name) + r"[^\n]*(\n\s+)?[^\n]*?" + r"\s+".join(map(re.escape, first_words.split()))
        assert re.search(pattern, text), f"impctl {command} --help does not describe {name}:\n{text}"
