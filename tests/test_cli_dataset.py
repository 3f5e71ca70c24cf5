"""Every subcommand names its dataset one way, a first positional DATASET; the old ``--manifest``
still works with a deprecation line; twice or never is a one-line error."""
import argparse

import pytest
from eval_fixtures import hand_sample, write_manifest

from amodal.cli import build_parser, main


def subcommands(parser: argparse.ArgumentParser, prefix: tuple[str, ...] = ()):
    """``(names, parser)`` of every leaf subcommand."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, child in action.choices.items():
                yield from subcommands(child, prefix + (name,))
            return
    yield prefix, parser


def test_every_dataset_argument_is_the_positional_DATASET():
    named = {}
    for names, parser in subcommands(build_parser()):
        for action in parser._actions:
            mentions = " ".join(action.option_strings) + " " + str(action.metavar) + " " + action.dest
            if "manifest" in mentions.lower() and "val" not in mentions:
                named.setdefault(" ".join(names), set()).add(
                    "DATASET" if not action.option_strings else action.option_strings[0])
    assert len(named) >= 10
    assert all("DATASET" in spellings for spellings in named.values()), named
    visible = {" ".join(names): [a.option_strings for a in parser._actions if a.help != argparse.SUPPRESS
                                 and "--manifest" in a.option_strings] for names, parser in subcommands(build_parser())}
    assert not any(visible.values()), "--manifest is hidden from --help"


@pytest.fixture
def manifest(tmp_path):
    return write_manifest(tmp_path, {"test": [hand_sample()]})


def test_the_old_spelling_works_with_a_deprecation_line(manifest, capsys, caplog):
    assert main(["eval", "--manifest", str(manifest), "--method", "visible"]) == 0
    old = capsys.readouterr().out
    assert "amodal eval: --manifest is deprecated; give the dataset as the first argument" in caplog.text
    assert main(["eval", str(manifest), "--method", "visible"]) == 0
    assert capsys.readouterr().out == old


def test_a_dataset_given_twice_or_not_at_all_is_one_error_line(manifest, capsys):
    assert main(["eval", str(manifest), "--manifest", str(manifest), "--method", "visible"]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        f"amodal: error: amodal eval: the dataset given twice ({manifest} and --manifest {manifest}); "
        "give it once, as the first argument"]
    assert main(["grasp", "points", "--masks", "visible"]) == 2
    assert capsys.readouterr().err.strip() == ("amodal: error: amodal grasp points needs a dataset: amodal grasp "
                                               "points DATASET ... (its manifest.json or folder)")
    assert main(["manifest", "info", str(manifest)]) == 0
