"""Every command uses each argument it accepts or refuses it, and leaves nothing behind.

Each test is a case the walkthrough of issue 30 found on the code before it: an argument
silently ignored, a folder left after an exit-2 error, a killed report's scratch folder kept
for ever, no way to skip the FEM from the command line.
"""

import json
import os
import pty
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pipelines.cli import main

from .conftest import SMALL_TOML

REPO = Path(__file__).resolve().parents[2]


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


@pytest.mark.slow  # a whole run through the installed command: 6 s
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
def test_a_simulation_beyond_the_memory_budget_is_refused_after_its_first_segment(tmp_path):
    # before: --t-end 1e9 ran on silently, its memory growing ~24 MB/s. Now the first
    # segment's rate of steps projects the whole run's records
    config = tmp_path / "budget.toml"
    config.write_text("[execution]\nmemory_budget = 1e9\n")
    out = tmp_path / "sim"
    done = _softreach("simulate", str(config), "--Fe", "3", "--Fc", "5", "--t-end", "1e9",
                      "--out", str(out))
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1
    assert "--t-end" in done.stderr and "> 1 GB ([execution] memory_budget)" in done.stderr
    assert not out.exists()  # neither the folder nor the segments of the refused run stay


@pytest.mark.slow  # the implicit dynamics compile on a first run (30 s cold)
def test_a_simulation_whose_steps_collapse_ends_saying_so(tmp_path):
    # before: --Fc 1e6 ran on with no end in sight, its steps 1e-8 s and shrinking; the least
    # step is now 1e-4 of the period of the robot's fastest mode (3.3e-8 s here)
    out = tmp_path / "sim"
    done = _softreach("simulate", "--Fe", "3", "--Fc", "1e6", "--out", str(out))
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1
    assert "--Fe, --Fc = (3.0, 1000000.0)" in done.stderr
    assert "no step above min_step" in done.stderr and "fastest mode" in done.stderr
    assert not out.exists()


#: A robot of 200 elements: a segment of the run takes about a second, its chunks 30 ms.
SLOW_ROBOT = "[robot]\nelements = 200\n[execution]\nmemory_budget = 1e11\n"


@pytest.mark.slow  # the implicit dynamics compile on a first run (30 s cold)
@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
def test_a_signal_stops_a_running_simulation_inside_its_segment(tmp_path, stop):
    # before: a stop came only between segments of 4096 steps (seconds on a fine robot),
    # SIGTERM outside a stage killed the command without a word
    config = tmp_path / "slow.toml"
    config.write_text(SLOW_ROBOT)
    out = tmp_path / "sim"
    running = subprocess.Popen(
        [sys.executable, "-m", "pipelines.cli", "simulate", str(config), "--Fe", "3", "--Fc",
         "5", "--t-end", "2", "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    while not list(out.glob(".cache/simulate-*/segment_00000.npz")):
        assert running.poll() is None, running.communicate()
        time.sleep(0.005)
    time.sleep(0.3)  # well inside the second segment (a second long), not between two
    running.send_signal(stop)
    _, stderr = running.communicate(timeout=60)
    assert running.returncode == 130, stderr
    assert stderr.count("\n") == 1 and "the same command resumes from there" in stderr
    kept = sorted(out.glob(".cache/simulate-*/segment_*.npz"))
    assert len(kept) == 2
    with np.load(kept[1]) as second:
        assert 0 < len(second["time"]) < 4096  # cut inside its segment, at a chunk's end


@pytest.mark.slow  # the implicit dynamics compile on a first run (30 s cold)
def test_an_undamped_simulation_says_its_last_instant_is_not_the_static_state(tmp_path):
    done = _softreach("simulate", "--Fe", "3", "--Fc", "5", "--t-end", "0.05", "--out",
                      str(tmp_path / "sim"))
    assert done.returncode == 0, done.stderr
    assert "damping 0 (the default)" in done.stdout and "--damping 0.1" in done.stdout


def _on_a_terminal(*args: str) -> tuple[int, str]:
    """The console command on a pseudo-terminal, as in a user's shell: exit code, output."""
    pid, terminal = pty.fork()
    if pid == 0:  # the child: the command, its stdout and stderr the terminal
        os.execv(sys.executable, [sys.executable, "-m", "pipelines.cli", *args])
    output = b""
    while True:
        try:
            chunk = os.read(terminal, 4096)
        except OSError:  # the command ended and closed the terminal
            break
        if not chunk:
            break
        output += chunk
    _, status = os.waitpid(pid, 0)
    os.close(terminal)
    return os.waitstatus_to_exitcode(status), output.decode(errors="replace")


@pytest.mark.slow  # the implicit dynamics compile on a first run (30 s cold)
def test_a_simulation_on_a_terminal_shows_its_progress_in_simulated_time(tmp_path):
    # before: no progress line, even on a terminal
    code, output = _on_a_terminal("simulate", "--Fe", "3", "--Fc", "5", "--t-end", "1",
                                  "--out", str(tmp_path / "sim"))
    assert code == 0, output
    assert re.search(r"simulate t = 0\.\d+ of 1 s", output)


@pytest.mark.slow  # a calibration in a pseudo-terminal: 6 s
def test_a_calibration_on_a_terminal_shows_its_progress_in_sweeps(tmp_path):
    # before: a calibration of minutes said nothing until it ended
    config = tmp_path / "small.toml"
    config.write_text(SMALL_TOML)
    assert main(["sweep", str(config), "--out", str(tmp_path / "data")]) == 0
    code, output = _on_a_terminal("calibrate", str(tmp_path / "data" / "workspace.nc"),
                                  str(config), "--params", "bending", "--out",
                                  str(tmp_path / "cal"))
    assert code == 0, output
    assert re.search(r"calibrate linear/moment law, fit: sweep \d+ of the model", output)


def test_a_stopped_run_says_which_stages_finished_as_well_as_what_the_stopped_one_kept(
    tmp_path, monkeypatch, capsys
):
    # before: a run stopped in its FEM said "no result was written" beside a workspace.nc
    config = tmp_path / "with_fem.toml"
    config.write_text(SMALL_TOML.replace("enabled = false", "enabled = true"))

    def stopped_in_the_fem(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("pipelines.run.validate_stage", stopped_in_the_fem)
    assert main(["run", str(config), "--out", str(tmp_path / "run")]) == 130
    said = capsys.readouterr().err
    assert said == ("softreach run: interrupted; workspace.nc written and up to date; the "
                    "stopped stage kept nothing\n")


@pytest.mark.slow  # two installed commands, each sweeping and fitting: 10-20 s
def test_a_target_the_surrogate_does_not_reach_but_the_rod_does_is_said_in_words(tmp_path):
    # before: x = 0 at Fe = 0 (the straight robot, just off the polynomial's range at Fc = 0)
    # printed "surrogate guess nan N", and with --json ended in a traceback (NaN in JSON)
    config = tmp_path / "small.toml"
    config.write_text(SMALL_TOML)
    done = _softreach("inverse", str(config), "--Fe", "0", "--x", "0", "--json")
    assert done.returncode == 0, done.stderr
    answer = json.loads(done.stdout)
    assert answer["status"] == "ok" and answer["Fc1"] == 0.0 and answer["Fc1_surrogate"] is None
    said = _softreach("inverse", str(config), "--Fe", "0", "--x", "0")
    assert said.returncode == 0 and "nan" not in said.stdout
    assert "the surrogate's range does not reach it" in said.stdout


@pytest.mark.slow  # two installed commands, each sweeping and fitting: 10-20 s
def test_a_chamber_left_off_by_the_3d_inverse_is_said_to_be_at_0_n():
    # before: chambers 2 and 3 of a target in chamber 1's bending plane (y = 0) printed as
    # "Fc2 = 1.02679752e-59 N", "Fc3 = 4.97236092e-32 N", elsewhere "1e-10 N" (the
    # least-squares iterates stay strictly inside the box)
    done = _softreach("inverse", "examples/workspace3d.toml", "--Fe", "0", "--target",
                      "0.01,0,-0.105", "--json", cwd=REPO)
    assert done.returncode == 1, done.stderr  # beyond the reach: the nearest point is said
    answer = json.loads(done.stdout)
    assert answer["Fc1"] > 0 and answer["Fc2"] == 0.0 and answer["Fc3"] == 0.0
    assert answer["y"] == pytest.approx(0.0, abs=1e-12)
    said = _softreach("inverse", "examples/workspace3d.toml", "--Fe", "0", "--target",
                      "0.01,0,-0.105", cwd=REPO)
    assert "Fc2 = 0 N (0 kPa)  Fc3 = 0 N (0 kPa)" in said.stdout
    assert re.search(r"nearest reachable point \(0\.00996\d*, 0, -0\.1087\d*\) m", said.stdout)


def test_run_skip_report_stops_after_the_fit_and_says_an_old_page_is_not_rebuilt(
    tmp_path, capsys
):
    # before: no way to leave the report out of a run (a 17 s page for each try of a config)
    config = tmp_path / "small.toml"
    config.write_text(SMALL_TOML)
    out = tmp_path / "run"
    assert main(["run", str(config), "--skip", "report", "--out", str(out)]) == 0
    assert (out / "fit.json").is_file() and not (out / "report").exists()
    (out / "report").mkdir()  # a page of an earlier run
    assert main(["run", str(config), "--skip", "report", "--out", str(out)]) == 0
    assert "report/ was not rebuilt (--skip report)" in capsys.readouterr().out


def test_run_skip_refuses_a_stage_the_others_read(tmp_path, capsys):
    assert main(["run", "--skip", "fit", "--out", str(tmp_path / "run")]) == 2
    said = capsys.readouterr().err
    assert said == ("softreach run: error: --skip = 'fit': stages among validate, report (the "
                    "sweep and the fit are what the others read)\n")
    assert not (tmp_path / "run").exists()
