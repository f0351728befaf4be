"""The ``falling-risk`` command line: one tool, one subcommand per job.

Every subcommand is a :class:`Command` registered under the entry-point
group ``falling_risk.commands`` in ``pyproject.toml``, so that each package
declares its commands beside its code and the core never imports the
packages above it: ``demo`` lives here, ``episode``, ``course`` and
``fig5`` in :mod:`robot.cli`, ``campaign`` and ``train`` in
:mod:`learning.cli`. ``falling-risk --help`` lists them.

What every command keeps to:

* help on every option, with its default;
* a bad argument, config, model file or dataset is reported in one line,
  ``falling-risk <command>: error: ...`` naming the key and the value, with
  exit status 2 and no traceback (the command raises :class:`UsageError`,
  an :class:`~falling_risk.errors.InvalidInputError` or an ``OSError`` for a
  file it cannot read); any other exception is a bug and shows its
  traceback;
* ``-v`` and ``-q`` set the level of :mod:`logging` (INFO by default, DEBUG
  with ``-v``, WARNING with ``-q``); results go to standard output, messages
  to standard error;
* long jobs show a progress bar (:func:`falling_risk.progress.progress`)
  on a terminal only, and not with ``-q``.

``python -m falling_risk`` runs the same tool.
"""

from __future__ import annotations

import argparse
import logging
from dataclasses import dataclass
from importlib.metadata import PackageNotFoundError, entry_points, version
from pathlib import Path
from typing import Callable

from falling_risk.bundled import DEFAULT_MODEL, DEMO_MEASUREMENTS
from falling_risk.demo import run as run_demo
from falling_risk.errors import InvalidInputError

#: The entry-point group that lists the tool's subcommands.
COMMANDS_GROUP = "falling_risk.commands"
PROG = "falling-risk"
_LOG_LEVELS = {-1: logging.WARNING, 0: logging.INFO, 1: logging.DEBUG}


class UsageError(InvalidInputError):
    """A command-line argument that cannot be used; the message names the option."""


def markdown_table(records: list[dict]) -> str:
    """A Markdown table of records with the same keys, one column per key, in the first record's order.

    Parameters
    ----------
    records : list of dict
        The rows; at least one, all with the first one's keys.

    Returns
    -------
    str
        The header, the rule and one line per record, without a final newline.

    Examples
    --------
    >>> print(markdown_table([{"seed": 0, "outcome": "goal"}, {"seed": 1, "outcome": "fall"}]))
    | seed | outcome |
    |---|---|
    | 0 | goal |
    | 1 | fall |
    """
    keys = list(records[0])
    return "\n".join(["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
                     + ["| " + " | ".join(str(r[k]) for k in keys) + " |" for r in records])


@dataclass(frozen=True)
class Command:
    """One subcommand of the tool.

    Parameters
    ----------
    name : str
        What the user types after ``falling-risk``.
    help : str
        One line for ``falling-risk --help``; the first sentence of the
        command's own help too.
    add_arguments : callable
        ``add_arguments(parser)`` declares the command's options, each with
        a ``help`` (the formatter adds the default).
    run : callable
        ``run(args)`` does the job with the parsed ``argparse.Namespace``;
        it returns nothing, or an exit status.
    description : str, optional
        More about the command, under its usage line.
    """

    name: str
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int | None]
    description: str = ""


class _Formatter(argparse.ArgumentDefaultsHelpFormatter):
    """Every option's default after its help, except where there is none to show (flags, None)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        if action.default in (None, False, argparse.SUPPRESS) or action.const is not None:
            return action.help
        return super()._get_help_string(action)


def registered_commands() -> dict[str, Command]:
    """The subcommands registered under :data:`COMMANDS_GROUP`, by name.

    Returns
    -------
    dict of str to Command
        Sorted by name. An entry point that does not give a
        :class:`Command` of its own name is a packaging bug and raises.
    """
    commands = {}
    for point in entry_points(group=COMMANDS_GROUP):
        if point.name in commands:
            continue  # the same distribution seen twice on sys.path
        command = point.load()
        if not isinstance(command, Command) or command.name != point.name:
            raise TypeError(f"entry point {point.name!r} = {point.value!r} is not the Command {point.name!r}")
        commands[point.name] = command
    return dict(sorted(commands.items()))


def _add_verbosity(parser: argparse.ArgumentParser, default=0) -> None:
    """``-v``/``-q``; a subcommand's take ``argparse.SUPPRESS`` so as not to undo the tool's own."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("-v", "--verbose", dest="verbosity", action="store_const", const=1, default=default,
                       help="more messages (DEBUG)")
    group.add_argument("-q", "--quiet", dest="verbosity", action="store_const", const=-1, default=default,
                       help="only warnings and errors, and no progress bars")


def build_parser(commands: dict[str, Command]) -> argparse.ArgumentParser:
    """The tool's parser: global options, then one subparser per command.

    Parameters
    ----------
    commands : dict of str to Command

    Returns
    -------
    argparse.ArgumentParser
    """
    parser = argparse.ArgumentParser(prog=PROG, formatter_class=_Formatter,
                                     description="Falling Risk of a multi-locomotion robot: the Bayesian network, "
                                                 "its DART simulation, learning and the locomotion layer.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    _add_verbosity(parser)
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for command in commands.values():
        sub = subparsers.add_parser(command.name, help=command.help, formatter_class=_Formatter,
                                    description="\n\n".join(filter(None, (command.help, command.description))))
        _add_verbosity(sub, default=argparse.SUPPRESS)
        command.add_arguments(sub)
        sub.set_defaults(command_parser=sub)
    return parser


def standalone_parser(command: Command, prog: str) -> argparse.ArgumentParser:
    """A parser for one command run on its own (a script in ``scripts/``), with the tool's conventions.

    Parameters
    ----------
    command : Command
    prog : str
        The name in the usage line, for example ``scripts/fall_rates.py``.

    Returns
    -------
    argparse.ArgumentParser
    """
    parser = argparse.ArgumentParser(prog=prog, formatter_class=_Formatter,
                                     description="\n\n".join(filter(None, (command.help, command.description))))
    _add_verbosity(parser)
    command.add_arguments(parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the tool: ``falling-risk COMMAND [options]``; returns the exit status.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        0 on success, 2 for a bad argument or input (reported in one line).
    """
    commands = registered_commands()
    args = build_parser(commands).parse_args(argv)
    return execute(commands[args.command], args, args.command_parser)


def run_standalone(command: Command, prog: str, argv: list[str] | None = None) -> int:
    """Parse ``argv`` for ``command`` alone and run it, as :func:`main` runs a subcommand.

    Parameters
    ----------
    command : Command
    prog : str
        The name in the usage line.
    argv : list of str, optional

    Returns
    -------
    int
        The exit status.
    """
    parser = standalone_parser(command, prog)
    return execute(command, parser.parse_args(argv), parser)


def execute(command: Command, args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    """Set up logging from ``-v``/``-q``, run the command, and report bad input in one line.

    Parameters
    ----------
    command : Command
    args : argparse.Namespace
        Parsed by ``parser``.
    parser : argparse.ArgumentParser
        The command's parser; its ``error`` prints the one-line report and
        exits with status 2.

    Returns
    -------
    int
        The command's exit status (0 when it returns None).
    """
    logging.basicConfig(level=_LOG_LEVELS[args.verbosity], format="%(name)s: %(message)s", force=True)
    try:
        status = command.run(args)
    except (InvalidInputError, OSError) as error:
        parser.error(_one_line(error))
    return 0 if status is None else int(status)


def _one_line(error: BaseException) -> str:
    if isinstance(error, OSError) and error.filename is not None:
        text = f"{error.filename}: {error.strerror or error}"
    else:
        text = str(error) or type(error).__name__
    return " ".join(text.split())


def _version() -> str:
    try:
        return version("falling-risk")
    except PackageNotFoundError:
        return "(not installed)"


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1.

    Parameters
    ----------
    text : str
        The argument as given on the command line.

    Returns
    -------
    int
        Its value.

    Raises
    ------
    argparse.ArgumentTypeError
        If the value is below 1.
    ValueError
        If the text is not an integer (argparse reports both as a usage error).
    """
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text}")
    return value


def non_negative_float(text: str) -> float:
    """argparse type: a finite number >= 0.

    Parameters
    ----------
    text : str
        The argument as given on the command line.

    Returns
    -------
    float
        Its value.

    Raises
    ------
    argparse.ArgumentTypeError
        If the value is negative, infinite or NaN.
    ValueError
        If the text is not a number (argparse reports both as a usage error).
    """
    value = float(text)
    if not (value >= 0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text}")
    return value


def fraction(one_allowed: bool):
    """argparse type factory: a number in (0, 1], or in (0, 1) when 1 is not ``one_allowed``.

    Parameters
    ----------
    one_allowed : bool
        Whether 1 itself is accepted.

    Returns
    -------
    callable
        The argparse type: text -> float, raising ``argparse.ArgumentTypeError`` outside the interval.
    """
    def parse(text: str) -> float:
        value = positive_float(text)
        if value > 1 or (value == 1 and not one_allowed):
            raise argparse.ArgumentTypeError(f"expected a number in (0, 1{']' if one_allowed else ')'}, got {text}")
        return value
    return parse


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0.

    Parameters
    ----------
    text : str
        The argument as given on the command line.

    Returns
    -------
    float
        Its value.

    Raises
    ------
    argparse.ArgumentTypeError
        If the value is not positive, infinite or NaN.
    ValueError
        If the text is not a number (argparse reports both as a usage error).
    """
    value = non_negative_float(text)
    if value == 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text}")
    return value


def _add_demo_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--model", default=None,
                        help="saved model, its path without suffix (default: the bundled learned model)")
    parser.add_argument("--measurements", default=None,
                        help="CSV of readings: time_s, then x1..x6, an empty field a sensor dropout, and "
                             "optionally gait, the gait walked (default: the bundled demo sequence, a simulated "
                             "walk)")
    parser.add_argument("--out", default="out", help="folder for risk.png and summary.txt")


def _run_demo(args: argparse.Namespace) -> None:
    print(run_demo(args.model or DEFAULT_MODEL, args.measurements or DEMO_MEASUREMENTS, args.out))
    print(f"wrote {Path(args.out) / 'risk.png'} and {Path(args.out) / 'summary.txt'}")


DEMO = Command(
    "demo", "Falling Risk over a measurement sequence: a plot of S(a) per gait and a text summary.",
    _add_demo_arguments, _run_demo,
    description="Evaluates a saved model on a CSV of readings (by default the bundled model on the bundled "
                "sequence) and writes OUT/risk.png and OUT/summary.txt.")
