"""Every option of every subcommand says its default (or that it is required) in its help."""

import argparse

from vlab.cli import _parser, subcommands


def test_every_option_help_states_its_default_or_that_it_is_required():
    parser = _parser(subcommands())
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    missing = []
    for name, sp in sub.choices.items():
        for action in sp._actions:
            if not action.option_strings or action.dest == "help" or action.nargs == 0:
                continue  # positional arguments and on/off flags
            text = (action.help or "").lower()
            if "default" not in text and "required" not in text:
                missing.append(f"vlab {name} {action.option_strings[-1]}")
    assert missing == []
    assert len(sub.choices) >= 9  # run, list, report, compare, demo, margins, bench, ...
