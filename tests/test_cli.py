"""The command line explains itself: --help per command, --version, one map= shorthand."""

import subprocess
import sys
from pathlib import Path

import pytest

from driving.cli import COMMANDS, main
from driving.commands.help import HELP

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("name", sorted(set(COMMANDS) - {"benchmark"}))
def test_each_command_help_says_what_it_does_and_its_key_options(name, capsys):
    with pytest.raises(SystemExit) as stop:
        main([name, "--help"])
    assert stop.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith(f"duckdrive {name}: ") and "key options" in out
    assert f"duckdrive {name} --cfg job" in out
    assert len(out.splitlines()) < 25  # not Hydra's config dump
    assert name in HELP


def test_required_options_are_marked():
    for name in ("train", "evaluate", "render", "collect", "pretrain", "compare", "results"):
        assert any("*" in d for _, d in HELP[name][1]), name


def test_benchmark_help_exits_zero():
    proc = subprocess.run([sys.executable, "-m", "driving", "benchmark", "--help"],
                          capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert proc.returncode == 0 and "duckdrive benchmark env" in proc.stdout


def test_a_script_shows_the_same_help():
    proc = subprocess.run([sys.executable, str(ROOT / "scripts" / "train.py"), "--help"],
                          capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert proc.returncode == 0 and proc.stdout.startswith("duckdrive train: ")


def test_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.startswith("duckdrive ")


def test_map_shorthand_sets_the_env_map_for_train_and_drive():
    from hydra import compose, initialize_config_dir

    import driving.training.schema  # noqa: F401
    from driving.commands import apply_map

    for config in ("train", "drive"):
        with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
            cfg = compose(config, overrides=["map=town"])
        apply_map(cfg)
        assert cfg.env.kwargs.map == "town", config
        with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
            plain = compose(config)
        apply_map(plain)
        assert plain.env.kwargs.map == "large_loop", config
