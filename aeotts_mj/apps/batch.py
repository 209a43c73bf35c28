"""Machinery shared by the batch commands (``aeotts reproduce``, ``aeotts sweep``).

* **Claims.** A run claims its output folder before it does any work, with an operation
  the file system makes atomic (``mkdir`` of a folder, or a file created with
  ``O_CREAT | O_EXCL``) and the claimant's PID written inside. A second run on the same
  folder finds the claim and stops at once (:class:`ClaimError`, one line, exit 2). A
  claim whose PID no longer runs is stale (the run was killed with no chance to clean up,
  e.g. SIGKILL or a power cut): it is reported with the command that removes it, never
  taken over silently, since the folder may hold something the user wants to look at.
* **Worker count.** :func:`worker_count` caps the requested processes at the number of
  tasks and of usable CPUs and refuses more than :data:`MAX_JOBS`.
* **Signals.** :func:`terminate_raises` turns SIGTERM into :class:`Terminated` (a
  ``KeyboardInterrupt``, so the same cleanup runs as for Ctrl-C), and
  :func:`worker_signals` is the initializer of every worker process: it ignores SIGINT
  (the parent, which gets Ctrl-C too, cancels the work and stops the workers) and takes
  SIGTERM's default action (die), so ``kill`` of a worker or of the process group works.
  :func:`signals_deferred` records both signals instead, for the parent's pool loop to
  act on at a safe point (never inside the executor's own locks).
"""

from __future__ import annotations

import errno
import os
import signal
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from aeotts_mj.core.errors import UserError

__all__ = [
    "MAX_JOBS", "CLAIM_PID_FILE", "EXIT_SIGINT", "EXIT_SIGTERM", "ClaimError", "Terminated",
    "pid_running", "claim_folder", "claim_file", "usable_cpus", "worker_count", "check_jobs",
    "terminate_raises", "sigint_ignored", "DeferredSignals", "signals_deferred", "worker_signals", "is_disk_full",
]

MAX_JOBS = 1024
"""Largest ``--jobs`` accepted [processes]: above the hardware threads of any current
two-socket server (2 × 192 cores × 2 threads = 768), so a larger value is a typo (and it
would be capped at the CPU count anyway)."""
CLAIM_PID_FILE = "CLAIM_PID"
"""Name of the file, inside a claimed partial folder, that holds the claimant's PID."""
EXIT_SIGINT, EXIT_SIGTERM = 128 + signal.SIGINT, 128 + signal.SIGTERM
"""Exit statuses after SIGINT (130) and SIGTERM (143): 128 + the signal number, the shell's
convention for a process that a signal stopped."""


class ClaimError(UserError, ValueError):
    """The output folder is claimed by another run (or a stale claim): one line, exit 2."""


class Terminated(KeyboardInterrupt):
    """SIGTERM arrived (raised by the handler of :func:`terminate_raises`)."""


def pid_running(pid: int) -> bool:
    """Whether a process with this PID exists (a zombie counts as gone).

    Parameters
    ----------
    pid : int
        Process id; 0 or negative is never running.
    """
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, belongs to someone else
        return True
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return True


def _read_pid(path: Path) -> int | None:
    try:
        return int(path.read_text(encoding="ascii").strip())
    except (OSError, ValueError):
        return None


def _refuse(target: Path, claim: Path, pid: int | None, remove: str) -> ClaimError:
    if pid is not None and pid_running(pid):
        return ClaimError(f"output folder {target} is being written by another aeotts run (PID {pid}, claim "
                          f"{claim}); wait for it to finish or choose another --out")
    who = f"PID {pid}, no longer running" if pid is not None else "no PID recorded"
    return ClaimError(f"output folder {target} has a stale claim {claim} ({who}): an earlier run was killed; "
                      f"look at it, then remove it ({remove}) or choose another --out")


def claim_folder(partial: Path, target: Path) -> Path:
    """Create the folder ``partial`` (a claim on ``target``) and write our PID into it.

    Parameters
    ----------
    partial : Path
        The claim folder, where the run writes until it renames it to ``target``.
    target : Path
        The output folder claimed (named in the error message).

    Raises
    ------
    ClaimError
        ``partial`` exists: another run's claim (its PID is running) or a stale one.
    OSError
        ``partial`` cannot be created (the caller reports it).
    """
    try:
        os.mkdir(partial)
    except FileExistsError:
        raise _refuse(target, partial, _read_pid(partial / CLAIM_PID_FILE), f"rm -r {partial}") from None
    (partial / CLAIM_PID_FILE).write_text(f"{os.getpid()}\n", encoding="ascii")
    return partial


@contextmanager
def claim_file(lock: Path, target: Path) -> Iterator[Path]:
    """Hold the lock file ``lock`` (created with O_EXCL, holding our PID) for the block;
    it is removed at the end, also on an exception or an interrupt.

    Parameters
    ----------
    lock : Path
        The lock file.
    target : Path
        The output it guards (named in the error message).

    Raises
    ------
    ClaimError
        ``lock`` exists: another run holds it, or it is stale.
    """
    try:
        fd = os.open(lock, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
    except FileExistsError:
        raise _refuse(target, lock, _read_pid(lock), f"rm {lock}") from None
    try:
        with os.fdopen(fd, "w", encoding="ascii") as fh:
            fh.write(f"{os.getpid()}\n")
        yield lock
    finally:
        try:
            lock.unlink()
        except FileNotFoundError:
            pass


def usable_cpus() -> int:
    """CPUs this process may run on (its affinity mask; ``os.cpu_count()`` without one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def worker_count(requested: int | None, tasks: int, what: str = "aeotts") -> int:
    """Processes to start for ``tasks`` tasks: ``requested`` (default: one per usable CPU)
    capped at ``min(tasks, usable_cpus())``; one line on standard error when an explicit
    request is capped (more processes than CPUs only time-slice the same cores).

    Parameters
    ----------
    requested : int, optional
        The ``--jobs`` value; None for one per usable CPU.
    tasks : int
        Number of tasks (cases) to run.
    what : str
        The command, prefixing the note on standard error.

    Raises
    ------
    ValueError
        ``requested`` is not an integer in [1, :data:`MAX_JOBS`].
    """
    if requested is not None:
        check_jobs(requested)
    cap = max(1, min(tasks, usable_cpus()))
    if requested is None:
        return cap
    if requested > cap:
        print(f"{what}: --jobs {requested} capped at {cap} ({usable_cpus()} usable CPUs, {tasks} cases)",
              file=sys.stderr)
        return cap
    return requested


def check_jobs(jobs: object) -> int:
    """``jobs`` if it is an integer in [1, :data:`MAX_JOBS`], else ValueError naming it.

    Parameters
    ----------
    jobs : object
        The ``--jobs`` value to check.
    """
    if isinstance(jobs, bool) or not isinstance(jobs, int):
        raise ValueError(f"--jobs must be an integer, got {jobs!r}")
    if not 1 <= jobs <= MAX_JOBS:
        raise ValueError(f"--jobs must lie in [1, {MAX_JOBS}], got {jobs}")
    return jobs


def _raise_terminated(signum, frame):
    raise Terminated(f"signal {signum}")


@contextmanager
def terminate_raises() -> Iterator[None]:
    """Within the block (main thread only), SIGTERM raises :class:`Terminated`; the
    previous handler comes back afterwards."""
    try:
        old = signal.signal(signal.SIGTERM, _raise_terminated)
    except ValueError:  # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


@contextmanager
def sigint_ignored() -> Iterator[None]:
    """Within the block (main thread only), SIGINT is ignored; processes started in it
    (``fork`` and ``exec`` alike: an ignored signal stays ignored across ``exec``, and
    Python keeps it so) inherit that, as :func:`worker_signals` does for a pool."""
    try:
        old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


class DeferredSignals:
    """The SIGINT or SIGTERM that arrived within :func:`signals_deferred`, acted on by
    :meth:`check` at a point the caller chooses."""

    def __init__(self) -> None:
        self.signum: int | None = None

    def _record(self, signum, frame) -> None:
        if self.signum is None:
            self.signum = signum

    def check(self) -> None:
        """Raise what the first signal stands for, if one arrived: ``KeyboardInterrupt``
        for SIGINT, :class:`Terminated` for SIGTERM; otherwise return."""
        if self.signum == signal.SIGINT:
            raise KeyboardInterrupt
        if self.signum is not None:
            raise Terminated(f"signal {self.signum}")


@contextmanager
def signals_deferred() -> Iterator[DeferredSignals]:
    """Within the block (main thread only), SIGINT and SIGTERM are recorded, not raised:
    the caller polls :meth:`DeferredSignals.check`. The previous handlers come back
    afterwards.

    Why: an exception raised by a signal handler lands at any bytecode, also inside
    ``concurrent.futures``' own code while it forks a worker, registers a work item or
    holds one of its locks, and can leave the executor in a state that its shutdown and
    the interpreter's exit (which joins the executor's thread) do not get out of. Seen once
    in CI: the parent of an interrupted study waiting in ``futex_do_wait`` for 60 s, its two
    workers never stopped; which of those states it was is not pinned down. Checked
    between library calls, the interrupt is raised only in our own code. Off the main
    thread the handlers cannot be set: the block then runs with the signals as they are,
    and :meth:`check` never raises."""
    pending = DeferredSignals()
    try:
        old_int = signal.signal(signal.SIGINT, pending._record)
    except ValueError:  # not the main thread
        yield pending
        return
    old_term = signal.signal(signal.SIGTERM, pending._record)
    try:
        yield pending
    finally:
        signal.signal(signal.SIGINT, old_int)
        signal.signal(signal.SIGTERM, old_term)


PR_SET_PDEATHSIG = 1
"""Linux prctl(2) option: the signal a process gets when its parent dies."""


def worker_signals() -> None:
    """Initializer of a worker process: SIGINT ignored (the parent handles Ctrl-C and
    stops the workers), SIGTERM back to its default action (terminate), and on Linux
    SIGTERM when the parent dies (``prctl(PR_SET_PDEATHSIG)``), so that a parent killed
    without cleanup (SIGKILL) leaves no worker running."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    parent = os.getppid()
    if sys.platform.startswith("linux"):
        import ctypes
        try:
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)


def is_disk_full(exc: BaseException) -> bool:
    """Whether ``exc`` is the file system running out of space or quota.

    Parameters
    ----------
    exc : BaseException
        The exception to classify.
    """
    return isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EDQUOT)
