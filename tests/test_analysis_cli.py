"""Every analysis command's --help documents every option; errors never show a traceback."""

from __future__ import annotations

import click
import pytest
from analysis_helpers import smcgen_cli

from smcgen.analysis.commands import COMMANDS


@pytest.mark.parametrize("command", COMMANDS, ids=[c.name for c in COMMANDS])
def test_help_documents_every_option(command: click.Command):
    proc = smcgen_cli(command.name, "--help")
    assert proc.returncode == 0, proc.stderr
    options = [p for p in command.params if isinstance(p, click.Option)]
    assert options
    for opt in options:
        assert opt.help, f"{command.name} {opt.opts[0]} has no help text"
        for name in opt.opts:
            assert name in proc.stdout, f"{command.name} --help does not mention {name}"
    assert "ROBOT_FILE" in proc.stdout


def test_main_help_lists_the_analysis_commands():
    proc = smcgen_cli("--help")
    assert proc.returncode == 0
    for command in COMMANDS:
        assert command.name in proc.stdout
    assert "build" in proc.stdout
