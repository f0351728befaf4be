"""The one command-line tool: every command registered, help on every option, bad input in one line."""

import argparse
import subprocess
import sys

import pytest

from falling_risk.cli import Command, UsageError, build_parser, main, registered_commands, run_standalone

COMMANDS = ("campaign", "course", "demo", "episode", "evaluate", "fig5", "online", "render", "train")


def test_every_command_is_registered_and_listed():
    commands = registered_commands()
    assert tuple(commands) == COMMANDS
    assert all(isinstance(c, Command) and c.name == name for name, c in commands.items())


@pytest.mark.parametrize("name", COMMANDS)
def test_every_option_has_help_and_shows_its_default(name):
    parser = build_parser(registered_commands())
    sub = parser._subparsers._group_actions[0].choices[name]
    for action in sub._actions:
        assert action.help, f"{name}: {action.option_strings or action.dest} has no help"
    formatter = sub._get_formatter()
    for action in sub._actions:
        if action.default is None and not action.required:  # no value to show: the help says what it does without
            assert "default" in action.help, f"{name}: {action.option_strings or action.dest} hides its default"
        elif action.default not in (False, argparse.SUPPRESS) and action.const is None and action.required is False:
            assert "%(default)s" in formatter._get_help_string(action), f"{name}: {action.dest} hides its default"


@pytest.mark.parametrize("argv, message", [
    (["demo", "--model", "no/such/model"], "no/such/model.json: model metadata file not found"),
    (["demo", "--measurements", "no_such.csv"], "no_such.csv: No such file or directory"),
    (["episode", "--course", "nowhere"], "course 'nowhere': no such file and no bundled course"),
    (["episode", "--speed", "0.5"], "speed_mps: expected a speed in [0, 0.2] m/s"),
    (["episode", "--gait", "brachiation"], "argument --gait: invalid choice: 'brachiation'"),
    (["course", "--strategy", "random"], "argument --strategy: invalid choice: 'random'"),
    (["campaign", "nosuch", "--out", "x"], "campaign 'nosuch': no such file and no bundled campaign"),
    (["train", "tiny", "--out", "x", "--workers", "0"], "argument --workers: expected an integer >= 1, got 0"),
    (["evaluate", "nowhere"], "nowhere/manifest.json: No such file or directory"),
], ids=["model file", "measurements file", "course", "speed", "gait", "strategy", "campaign", "workers", "episodes"])
def test_bad_input_is_one_line_naming_it_and_exit_status_2(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == 2
    errors = [line for line in capsys.readouterr().err.splitlines() if "error:" in line]
    assert len(errors) == 1 and errors[0].startswith(f"falling-risk {argv[0]}: error: ") and message in errors[0]


def test_a_bad_parameter_file_is_named_with_its_key(tmp_path, capsys):
    (tmp_path / "p.toml").write_text("horizon_steps = -3\n")
    with pytest.raises(SystemExit):
        main(["fig5", "--params", str(tmp_path / "p.toml"), "--out", str(tmp_path / "f.png")])
    assert f"{tmp_path / 'p.toml'}: horizon_steps: must lie in" in capsys.readouterr().err


def test_from_a_shell_bad_input_prints_no_traceback(tmp_path):
    result = subprocess.run([sys.executable, "-m", "falling_risk", "demo", "--model", str(tmp_path / "none")],
                            capture_output=True, text=True)
    assert result.returncode == 2
    assert "Traceback" not in result.stderr and result.stderr.strip().splitlines()[-1].startswith(
        "falling-risk demo: error:")


def test_a_bug_is_not_hidden_as_bad_input():
    def broken(args):
        raise KeyError("a bug")

    with pytest.raises(KeyError):
        run_standalone(Command("broken", "A command with a bug.", lambda parser: None, broken), "broken", [])


def test_a_usage_error_of_a_standalone_command_exits_2(capsys):
    def refuse(args):
        raise UsageError("--thing: expected something else")

    with pytest.raises(SystemExit) as exit_:
        run_standalone(Command("refusing", "A command that refuses.", lambda parser: None, refuse), "refusing", [])
    assert exit_.value.code == 2 and "refusing: error: --thing: expected something else" in capsys.readouterr().err


def test_quiet_and_verbose_set_the_log_level(tmp_path):
    import logging

    assert main(["-q", "fig5", "--out", str(tmp_path / "a.png")]) == 0
    assert logging.getLogger().level == logging.WARNING
    assert main(["fig5", "-v", "--out", str(tmp_path / "b.png")]) == 0
    assert logging.getLogger().level == logging.DEBUG
