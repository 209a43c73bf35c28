"""The batch commands' shared machinery (aeotts_mj/apps/batch.py) and `aeotts reproduce` under
concurrency and signals: output-folder claims, the --jobs bound, SIGINT/SIGTERM.

The signal tests start `python -m aeotts_mj reproduce` in a session of its own (its own
process group), wait until its two worker processes exist (the study has started work),
send the signal and check the exit status, the time to exit, that no process of the group
is left, and that neither the output folder nor its claim remains.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from aeotts_mj import cli
from aeotts_mj.apps import batch, study

ROOT = Path(__file__).resolve().parent.parent
EXIT_WITHIN_S = 15.0
"""Bound on the time from the signal to the exit [s]. The parent stops its workers with
SIGTERM (they die at once) and waits at most study.WORKER_STOP_S = 2 s for each of the two
before SIGKILL, then removes the partial folder; about 2 s are measured on an idle machine.
15 s leaves room for a machine shared by four agents on two cores, and is still far below
the minutes a study runs (a hang or a wait for the running cases would exceed it)."""
START_WITHIN_S = 120.0
"""Wait for the study to start its workers [s] (imports, the parameter set, ZN gains)."""


def _children(pid: int) -> list[int]:
    """PIDs whose parent is ``pid`` (from /proc; psutil is not a dependency)."""
    out = []
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/stat", encoding="ascii", errors="replace") as fh:
                fields = fh.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            out.append(int(d))
    return out


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def _start_reproduce(out: Path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "aeotts_mj", "reproduce", "--out", str(out), "--jobs", "2",
                             "--quiet", "--no-recordings"], cwd=out.parent, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            # as from a terminal, even if this test runs in a background job (which
                            # would start it with SIGINT ignored, and Python keeps an ignored SIGINT)
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + START_WITHIN_S
    while len(_children(proc.pid)) < 2:
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            pytest.fail(f"reproduce did not start its workers (exit {proc.returncode}): "
                        f"{proc.communicate()[1][-2000:]}")
        time.sleep(0.2)
    return proc


def _stop(proc: subprocess.Popen, send) -> tuple[int, float, str]:
    workers = _children(proc.pid)
    t0 = time.monotonic()
    send()
    try:
        _, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        stacks = subprocess.run(["ps", "-o", "pid,stat,wchan:20,cmd", "-g", str(proc.pid)], capture_output=True,
                                text=True).stdout
        os.killpg(proc.pid, signal.SIGKILL)
        pytest.fail(f"reproduce did not exit within 60 s of the signal; its processes:\n{stacks}")
    took = time.monotonic() - t0
    for _ in range(50):  # the workers are reaped by init once the parent has gone
        if not _group_alive(proc.pid):
            break
        time.sleep(0.1)
    assert not _group_alive(proc.pid), f"processes left in the group (workers were {workers})"
    assert not any(batch.pid_running(w) for w in workers)
    return proc.returncode, took, err


@pytest.mark.slow
def test_sigterm_stops_reproduce_and_a_second_run_is_refused(tmp_path):
    out = tmp_path / "study"
    proc = _start_reproduce(out)
    claim = tmp_path / "study.partial"
    assert (claim / batch.CLAIM_PID_FILE).read_text().strip() == str(proc.pid)
    # a second run on the same folder: refused at once, one line, exit 2
    second = subprocess.run([sys.executable, "-m", "aeotts_mj", "reproduce", "--out", str(out), "--quiet"],
                            cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(ROOT)}, capture_output=True,
                            text=True, timeout=120)
    assert second.returncode == 2
    lines = second.stderr.strip().splitlines()
    assert len(lines) == 1 and "being written by another aeotts run" in lines[0] and str(proc.pid) in lines[0]
    assert proc.poll() is None  # the first run is untouched
    rc, took, err = _stop(proc, lambda: proc.send_signal(signal.SIGTERM))
    assert rc == 143, err
    assert took < EXIT_WITHIN_S
    assert "Traceback" not in err and "terminated" in err
    assert not out.exists() and not claim.exists()


@pytest.mark.slow
def test_sigint_to_the_group_stops_reproduce(tmp_path):
    out = tmp_path / "study"
    proc = _start_reproduce(out)
    rc, took, err = _stop(proc, lambda: os.killpg(proc.pid, signal.SIGINT))
    assert rc == 130, err
    assert took < EXIT_WITHIN_S
    assert "Traceback" not in err and "interrupted" in err   # workers ignore SIGINT: no traceback of theirs
    assert not out.exists() and not (tmp_path / "study.partial").exists()


# ------------------------------------------------------------------ claims (no simulation)
def _dead_pid() -> int:
    """The PID of a process that has exited (and been reaped)."""
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_a_stale_claim_is_reported_with_how_to_remove_it(tmp_path, paper):
    out = tmp_path / "study"
    claim = tmp_path / "study.partial"
    claim.mkdir()
    pid = _dead_pid()
    (claim / batch.CLAIM_PID_FILE).write_text(f"{pid}\n")
    with pytest.raises(study.StudyError) as err:
        study.reproduce(paper, out, jobs=1, progress=False)
    msg = str(err.value)
    assert "stale claim" in msg and f"PID {pid}, no longer running" in msg and f"rm -r {claim}" in msg
    assert claim.is_dir() and not out.exists()         # not taken over, not removed


def test_a_live_claim_file_is_refused_and_released_after_the_block(tmp_path):
    lock = tmp_path / ".lock"
    with batch.claim_file(lock, tmp_path):
        assert lock.read_text().strip() == str(os.getpid())
        with pytest.raises(batch.ClaimError, match=f"another aeotts run \\(PID {os.getpid()}"):
            with batch.claim_file(lock, tmp_path):
                pass
        assert lock.exists()                          # the refused second claim did not remove ours
    assert not lock.exists()


def test_default_folder_skips_a_claimed_name(tmp_path):
    (tmp_path / "reproduce.partial").mkdir()
    assert study.free_folder(tmp_path / "reproduce") == tmp_path / "reproduce-2"


# ------------------------------------------------------------------ --jobs
def test_jobs_are_capped_at_cases_and_cpus(capsys):
    cpus = len(os.sched_getaffinity(0))              # independent of batch.usable_cpus
    assert batch.worker_count(None, 1000) == cpus
    assert batch.worker_count(None, 1) == 1
    assert batch.worker_count(500, 1000) == cpus
    note = capsys.readouterr().err.strip().splitlines()
    assert len(note) == 1 and f"--jobs 500 capped at {cpus}" in note[0]
    assert batch.worker_count(1, 1000) == 1 and capsys.readouterr().err == ""


@pytest.mark.parametrize("value", ["0", str(batch.MAX_JOBS + 1), "10000", "two"])
@pytest.mark.parametrize("command", [["reproduce"], ["sweep", "spec.toml"]])
def test_absurd_jobs_are_refused(capsys, command, value):
    with pytest.raises(SystemExit) as exc:
        cli.main(command + ["--jobs", value])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--jobs" in err[0]


def test_workers_take_sigterm_and_leave_sigint_to_the_parent():
    """In a process forked under terminate_raises (as the pool's workers are), the
    initializer restores SIGTERM's default action (a worker must die on kill) and ignores
    SIGINT (Ctrl-C reaches the whole group; the parent stops the workers)."""
    with batch.terminate_raises():
        assert signal.getsignal(signal.SIGTERM) is batch._raise_terminated
        r, w = os.pipe()
        pid = os.fork()
        if pid == 0:  # the child: report the dispositions after the initializer
            batch.worker_signals()
            ok = (signal.getsignal(signal.SIGTERM) == signal.SIG_DFL
                  and signal.getsignal(signal.SIGINT) == signal.SIG_IGN)
            os.write(w, b"1" if ok else b"0")
            os._exit(0)
        os.close(w)
        got = os.read(r, 1)
        os.close(r)
        os.waitpid(pid, 0)
    assert got == b"1"
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL   # the parent's handler is restored


@pytest.mark.slow
def test_sigkill_of_reproduce_leaves_no_worker_and_a_stale_claim(tmp_path, paper):
    """A parent killed without cleanup: the workers follow it (PR_SET_PDEATHSIG) and the
    claim stays, reported as stale by the next run."""
    out = tmp_path / "study"
    proc = _start_reproduce(out)
    rc, _, _ = _stop(proc, lambda: proc.send_signal(signal.SIGKILL))
    assert rc == -signal.SIGKILL
    assert (tmp_path / "study.partial" / batch.CLAIM_PID_FILE).read_text().strip() == str(proc.pid)
    with pytest.raises(study.StudyError, match=f"stale claim .*PID {proc.pid}, no longer running"):
        study.reproduce(paper, out, jobs=1, progress=False)


# ------------------------------------------------------------------ deferred signals (no simulation)
@pytest.mark.parametrize("signum, raised", [(signal.SIGINT, KeyboardInterrupt), (signal.SIGTERM, batch.Terminated)])
def test_signals_deferred_records_and_raises_only_at_check(signum, raised):
    """Within the block a signal is recorded, not raised (so it cannot land inside the
    executor's locks); check() raises what it stands for; the first signal wins; the
    previous handlers come back afterwards."""
    before = (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM))
    with batch.signals_deferred() as pending:
        pending.check()                                   # nothing arrived: returns
        os.kill(os.getpid(), signum)
        other = signal.SIGTERM if signum == signal.SIGINT else signal.SIGINT
        os.kill(os.getpid(), other)
        for _ in range(100):                              # the handler runs at the next bytecode
            if pending.signum is not None:
                break
            time.sleep(0.001)
        assert pending.signum == signum
        with pytest.raises(raised) as info:
            pending.check()
        assert type(info.value) is raised
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before
