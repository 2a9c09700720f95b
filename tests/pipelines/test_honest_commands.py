"""Every command uses each argument it accepts or refuses it, and leaves nothing behind.

Each test is a case the walkthrough of issue 30 found on the code before it: an argument
silently ignored, a folder left after an exit-2 error, a killed report's scratch folder kept
for ever, no way to skip the FEM from the command line.
"""

import subprocess
import sys

import pytest

from pipelines.cli import main

from .conftest import SMALL_TOML


def _softreach(*args: str, cwd=None) -> subprocess.CompletedProcess:
    """The console command in a fresh process, as a user runs it."""
    return subprocess.run([sys.executable, "-m", "pipelines.cli", *args], capture_output=True,
                          text=True, cwd=cwd, check=False)


@pytest.mark.parametrize("beside", [["other.toml"], ["--preset", "paper"],
                                    ["--config", "other.toml"]])
def test_an_inverse_on_a_run_refuses_a_config_or_preset_beside_it(tmp_path, beside):
    # before: `inverse CONFIG --run DIR` answered for the run's robot and dropped CONFIG (a
    # different robot, a missing or a garbage file alike) and --preset without a word
    done = _softreach("inverse", *beside, "--run", str(tmp_path / "run"), "--Fe", "3",
                      "--x", "0.01", cwd=tmp_path)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1
    assert done.stderr.startswith("softreach inverse: error: --run")
    assert "not both" in done.stderr


def test_a_fit_refused_for_its_inputs_leaves_no_out_folder(tmp_path):
    # before: the --out folder (and its new parent) stayed, empty, after the exit-2 error
    config = tmp_path / "small.toml"
    config.write_text(SMALL_TOML)
    run = tmp_path / "run"
    assert main(["sweep", str(config), "--out", str(run)]) == 0
    out = tmp_path / "new" / "fit"
    done = _softreach("fit", str(run / "workspace.nc"), "--inputs", "Fe,zz", "--out", str(out))
    assert done.returncode == 2 and "--inputs" in done.stderr
    assert not (tmp_path / "new").exists()


def test_a_user_error_keeps_an_out_folder_that_was_there(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("the user's")
    bad = tmp_path / "bad.toml"
    bad.write_text('[sweep]\ncenterline = "no"\n')
    assert main(["sweep", str(bad), "--out", str(out)]) == 2
    assert [p.name for p in out.iterdir()] == ["notes.txt"]


def test_the_scratch_folder_of_a_killed_report_goes_with_the_next_command(tmp_path):
    # before: a kill during the report left DIR/.report-<pid>-<hex>/ for ever
    config = tmp_path / "small.toml"
    config.write_text(SMALL_TOML)
    run = tmp_path / "run"
    assert main(["sweep", str(config), "--out", str(run)]) == 0
    scratch = run / ".report-4242-0badf00d"
    scratch.mkdir()
    (scratch / "index.html").write_text("<html>half a page")
    assert main(["sweep", str(config), "--out", str(run)]) == 0  # holds the folder: tidies it
    assert not scratch.exists()
    assert (run / "workspace.nc").is_file()


@pytest.mark.slow  # a whole run (sweep, fit, report: 20 s)
def test_run_no_fem_skips_the_fem_check_of_a_config_that_asks_for_it(tmp_path):
    # before: a user had to edit a copy of the config to skip a multi-minute FEM check
    config = tmp_path / "with_fem.toml"
    config.write_text(SMALL_TOML.replace("enabled = false", "enabled = true"))
    out = tmp_path / "run"
    done = _softreach("run", str(config), "--no-fem", "--out", str(out))
    assert done.returncode == 0, done.stderr
    assert (out / "workspace.nc").is_file() and (out / "report" / "index.html").is_file()
    assert not (out / "validation.nc").exists()
    assert "validate stage" not in done.stdout


@pytest.mark.slow  # a whole run and two reruns (40 s)
def test_every_file_a_stage_wrote_is_verified_and_a_damaged_one_rewritten(tmp_path, capsys):
    # before: stages.json recorded workspace.nc, fit.json and report/index.html only, so a
    # coefficients.csv replaced by junk or a deleted figure stayed while the run said "up to
    # date (inputs unchanged, outputs verified)"
    config = tmp_path / "small.toml"
    config.write_text(SMALL_TOML)
    out = tmp_path / "run"
    assert main(["run", str(config), "--out", str(out)]) == 0
    table = (out / "coefficients.csv").read_text()
    (out / "coefficients.csv").write_text("junk\n")
    figure = out / "report" / "stability.png"
    picture = figure.read_bytes()
    figure.unlink()
    capsys.readouterr()
    assert main(["run", str(config), "--out", str(out)]) == 0
    said = capsys.readouterr().out
    assert "warning: fit stage reruns: coefficients.csv changed since this stage wrote it" in said
    assert "warning: report stage reruns: report/stability.png is missing" in said
    assert (out / "coefficients.csv").read_text() == table
    assert figure.read_bytes()[:8] == picture[:8] and figure.stat().st_size > 0
    capsys.readouterr()
    assert main(["run", str(config), "--out", str(out)]) == 0
    assert "reruns" not in capsys.readouterr().out


def test_a_run_compared_with_itself_is_refused(tmp_path):
    # before: `compare RUN RUN` wrote a page of one robot beside itself
    config = tmp_path / "small.toml"
    config.write_text(SMALL_TOML)
    run = tmp_path / "run"
    assert main(["sweep", str(config), "--out", str(run)]) == 0
    done = _softreach("compare", str(run), str(tmp_path / "." / "run"), "--out",
                      str(tmp_path / "page"))
    assert done.returncode == 2 and "given before" in done.stderr
    assert done.stderr.count("\n") == 1
    assert not (tmp_path / "page").exists()


@pytest.mark.slow  # the implicit dynamics compile on a first run (30 s cold)
@pytest.mark.parametrize("loads", [["--t-end", "1e9"], ["--Fc", "1e6"]])
def test_a_simulation_beyond_the_memory_budget_is_refused_after_its_first_segment(
    tmp_path, loads
):
    # before: --t-end 1e9 ran on silently, its memory growing ~24 MB/s; --Fc 1e6 ran on with
    # no end in sight. Now the first segment's rate of steps projects the whole run's records
    config = tmp_path / "budget.toml"
    config.write_text("[execution]\nmemory_budget = 1e9\n")
    options = {"--Fe": "3", "--Fc": "5", **dict(zip(loads[::2], loads[1::2], strict=True))}
    out = tmp_path / "sim"
    done = _softreach("simulate", str(config), *[x for kv in options.items() for x in kv],
                      "--out", str(out))
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1
    assert "--t-end" in done.stderr and "> 1 GB ([execution] memory_budget)" in done.stderr
    assert not out.exists()  # neither the folder nor the segments of the refused run stay


@pytest.mark.slow  # the implicit dynamics compile on a first run (30 s cold)
def test_an_undamped_simulation_says_its_last_instant_is_not_the_static_state(tmp_path):
    done = _softreach("simulate", "--Fe", "3", "--Fc", "5", "--t-end", "0.05", "--out",
                      str(tmp_path / "sim"))
    assert done.returncode == 0, done.stderr
    assert "damping 0 (the default)" in done.stdout and "--damping 0.1" in done.stdout
