"""The distribution: the wheel holds every package and config, and its `duckdrive` runs anywhere.

The wheel is built from a copy of the sources (nothing is written into the checkout)
and installed with --no-deps into a fresh venv that sees this venv's
site-packages through a .pth file: no download, and `driving` is imported from
the wheel, never from the checkout (the commands run from a folder outside it).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

from driving import cli

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ("pyproject.toml", "README.md", "driving", "autoencoder", "rewards", "conf")


def run(cmd: list, cwd: Path, timeout: int = 300) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["WANDB_MODE"] = "disabled"
    r = subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True,
                       timeout=timeout)
    assert r.returncode == 0, (cmd, r.stdout[-2000:], r.stderr[-3000:])
    return r


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    src = tmp_path_factory.mktemp("src")
    for name in SOURCES:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, src / name,
                            ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        else:
            shutil.copy2(ROOT / name, src / name)
    out = tmp_path_factory.mktemp("dist")
    run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--no-index",
         "-q", "-w", out, src], cwd=src)
    (path,) = out.glob("duckdrive-*.whl")
    return path


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory) -> Path:
    """A fresh venv holding the wheel; the dependencies are this venv's, seen through a .pth."""
    venv = tmp_path_factory.mktemp("venv")
    run([sys.executable, "-m", "venv", "--without-pip", venv], cwd=venv)
    python = venv / "bin" / "python"
    site = run([python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
               cwd=venv).stdout.strip()
    # A path line in a .pth is appended after the venv's own site-packages, and the
    # .pth files in that folder (the checkout's editable finder) are not run.
    Path(site, "dependencies.pth").write_text(sysconfig.get_path("purelib") + "\n")
    run([sys.executable, "-m", "pip", "--python", python, "install", "--no-deps", "--no-index",
         "-q", wheel], cwd=venv)
    return venv


def test_the_wheel_holds_every_package_config_map_and_mesh(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    expected = {str(p.relative_to(ROOT)) for package in ("driving", "autoencoder", "rewards")
                for p in (ROOT / package).rglob("*")
                if p.suffix in (".py", ".yaml", ".obj") and "__pycache__" not in p.parts}
    expected |= {"duckdrive_conf/" + str(p.relative_to(ROOT / "conf"))
                 for p in (ROOT / "conf").rglob("*") if p.suffix in (".py", ".yaml")}
    assert expected - names == set(), "add the missing package to pyproject's packages list"
    entry_points = next(n for n in names if n.endswith(".dist-info/entry_points.txt"))
    assert "duckdrive = driving.cli:main" in zipfile.ZipFile(wheel).read(entry_points).decode()


def test_duckdrive_drive_from_the_installed_wheel_writes_video_and_summary(installed, tmp_path):
    where = run([installed / "bin" / "python", "-c", "import driving; print(driving.__file__)"],
                cwd=tmp_path).stdout.strip()
    assert Path(where).is_relative_to(installed), where  # the wheel's copy, not the checkout
    run([installed / "bin" / "duckdrive", "drive", "steps=20"], cwd=tmp_path)
    (summary_path,) = tmp_path.glob("outputs/drive/*/summary.json")
    summary = json.loads(summary_path.read_text())
    assert summary["episode_length"] == 20
    assert (summary_path.parent / "drive.mp4").stat().st_size > 1000
    assert (summary_path.parent / "camera.png").exists()


def test_train_config_composes_from_the_wheel_with_its_typed_schema(installed, tmp_path):
    python = installed / "bin" / "python"
    job = run([python, "-m", "driving", "train", "algo=ddpg", "--cfg", "job"], cwd=tmp_path).stdout
    assert "_target_: driving.agents.ddpg.DDPGAgent" in job and "replay:" in job
    duckdrive = installed / "bin" / "duckdrive"
    assert "train_schema" in run([duckdrive, "train", "--info", "defaults"], cwd=tmp_path).stdout
    assert "pkg://duckdrive_conf" in run([duckdrive, "train", "--info", "searchpath"],
                                         cwd=tmp_path).stdout


def test_script_and_entry_point_compose_the_same_config(tmp_path):
    overrides = ["env.kwargs.map=town", "steps=7", "--cfg", "job"]
    script = run([sys.executable, ROOT / "scripts" / "drive.py", *overrides], cwd=ROOT).stdout
    command = run([sys.executable, "-m", "driving", "drive", *overrides], cwd=tmp_path).stdout
    assert script == command and "map: town" in script


def test_an_unknown_command_exits_2_with_the_command_list(capsys):
    assert cli.main(["trian"]) == 2
    err = capsys.readouterr().err
    assert "unknown command 'trian'" in err and all(name in err for name in cli.COMMANDS)


def test_every_command_names_a_module_with_a_main():
    for name, (module, _) in cli.COMMANDS.items():
        path = ROOT / "driving" / "commands" / f"{module}.py"
        assert "def main(" in path.read_text(), name
        assert (ROOT / "scripts" / f"{module}.py").exists(), f"scripts/{module}.py wraps {name}"


def test_evaluation_commands_take_one_torch_thread_unless_told(monkeypatch):
    """evaluate, results and render_video default to num_threads 1 (measured: two threads
    evaluated a pixel policy 3.5x slower beside a training); a bad value names its config."""
    import torch
    from hydra import compose, initialize_config_dir

    from driving.commands import set_torch_threads

    for name in ("evaluate", "render_video", "results"):
        with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
            assert compose(name).num_threads == 1, name
    calls = []
    monkeypatch.setattr(torch, "set_num_threads", calls.append)
    set_torch_threads(1, "conf/evaluate.yaml")
    set_torch_threads(None, "conf/evaluate.yaml")  # torch's default left alone
    assert calls == [1]
    for bad in (0, -2, 1.5, "two", True):
        with pytest.raises(ValueError, match=r"conf/evaluate\.yaml: num_threads must be"):
            set_torch_threads(bad, "conf/evaluate.yaml")


def test_the_library_api_loads_lazily_and_import_of_the_world_stays_light():
    code = ("import sys, driving.world, driving; heavy = {'torch', 'pybullet', 'hydra'} & "
            "set(sys.modules); assert not heavy, heavy; "
            "from driving.training import factory; "
            "assert driving.load_policy is factory.load_policy; "
            "assert driving.make_env_from_run is factory.make_env_from_run")
    run([sys.executable, "-c", code], cwd=ROOT)
