"""Every command's --help shows its text as written: rich markup must not swallow a
bracketed word such as `[scene]` (it reads [..] as a style unless escaped)."""

import re

import pytest
import typer
from typer.testing import CliRunner

from sweep.cli import app

COMMANDS = typer.main.get_command(app).commands
BRACKETED = re.compile(r"\\?\[[A-Za-z_.\[\]]+\]")


def texts(command) -> list[str]:
    return [command.help or ""] + [getattr(p, "help", None) or "" for p in command.params]


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_help_shows_every_bracketed_word(name):
    result = CliRunner().invoke(app, [name, "--help"], terminal_width=200)
    assert result.exit_code == 0, result.output
    shown = " ".join(result.stdout.replace("│", " ").split())
    for text in texts(COMMANDS[name]):
        for token in BRACKETED.findall(text):
            word = token.replace("\\", "")
            assert word in shown, f"masweep {name} --help lost {word!r}"


def test_accuracy_help_names_the_scene_table():
    result = CliRunner().invoke(app, ["accuracy", "--help"], terminal_width=200)
    shown = " ".join(result.stdout.replace("│", " ").split())
    assert "the base scene, the [scene] table without the sweep" in shown
