"""What a run sets in its process for itself, without leaking into the next run: environment
variables and signal handlers; and which scheduler job it is.

A launcher may run several jobs one after another in one process (Hydra's basic launcher;
joblib's loky workers are reused across jobs). A run that set `os.environ.setdefault(...)`
would hand its value to every later job in that process, which then silently ignored its
own setting. `set_for_job` remembers what it set: a value someone else put there (the user's
`WANDB_MODE=offline` in the shell, a test's monkeypatch) still wins, while a value an
earlier job set is replaced or removed. `StopSignals` puts the handlers it replaced back.
"""

from __future__ import annotations

import logging
import os
import signal
import threading
from types import FrameType
from typing import Any

log = logging.getLogger(__name__)

_SET_BY_JOBS: dict[str, str] = {}
"""What set_for_job last put into os.environ, per name."""


def set_for_job(name: str, value: str | None) -> str | None:
    """Set `name` to `value` for this job (None: unset it) unless something other than an
    earlier job set it; return the value now in force."""
    current = os.environ.get(name)
    if current is not None and _SET_BY_JOBS.get(name) != current:
        return current  # the user's (or the caller's) own setting
    if value is None:
        os.environ.pop(name, None)
        _SET_BY_JOBS.pop(name, None)
    else:
        os.environ[name] = _SET_BY_JOBS[name] = value
    return os.environ.get(name)


def job_id() -> str | None:
    """The scheduler's id of this job, which a requeued job keeps: submitit's (its local
    executor's, SLURM's), else SLURM's own (array jobs as `<array job>_<task>`); None outside
    a scheduler's job."""
    if os.environ.get("SUBMITIT_EXECUTOR"):
        import submitit

        return str(submitit.JobEnvironment().job_id)
    if os.environ.get("SLURM_ARRAY_JOB_ID") and os.environ.get("SLURM_ARRAY_TASK_ID"):
        return f"{os.environ['SLURM_ARRAY_JOB_ID']}_{os.environ['SLURM_ARRAY_TASK_ID']}"
    return os.environ.get("SLURM_JOB_ID")


def requeued_job_id() -> str | None:
    """job_id() where this process may be a requeued start of that job, else None: any
    submitit job (it calls the task once per start, so a checkpoint saved under its id is
    a previous start's), and a SLURM job that SLURM restarted (SLURM_RESTART_COUNT >= 1).
    Not a first SLURM start, which may be an interactive allocation running one run after
    another in one folder."""
    if os.environ.get("SUBMITIT_EXECUTOR"):
        return job_id()
    try:
        restarts = int(os.environ.get("SLURM_RESTART_COUNT") or 0)
    except ValueError:
        restarts = 0
    return job_id() if restarts >= 1 else None


def _preemption_signal() -> signal.Signals | None:
    """The signal a submitit job is warned with before preemption or its time limit (USR2
    unless SUBMITIT_PREEMPT_SIGNAL names another), where this process is one."""
    if not os.environ.get("SUBMITIT_EXECUTOR"):
        return None
    return getattr(signal, "SIG" + os.environ.get("SUBMITIT_PREEMPT_SIGNAL", "USR2"), None)


class StopSignals:
    """While entered, SIGTERM and SIGINT (and in a submitit job its preemption signal) ask
    the loop to stop instead of killing it: `signum` is set, and the loop stops at its next
    step boundary, saves and calls `exit()`. A second signal of the same kind acts as if no
    handler were here (Ctrl-C twice: KeyboardInterrupt). Outside the main thread, where
    Python cannot set handlers, it does nothing (and says so).
    """

    def __init__(self) -> None:
        self.signum: int | None = None
        self._previous: dict[int, Any] = {}

    def __enter__(self) -> StopSignals:
        if threading.current_thread() is not threading.main_thread():
            log.info("not the main thread: SIGTERM and SIGINT stop this run without a checkpoint")
            return self
        wanted = [signal.SIGTERM, signal.SIGINT]
        preempt = _preemption_signal()
        if preempt is not None and callable(signal.getsignal(preempt)):
            wanted.append(preempt)  # submitit's handler: it checkpoints and requeues the job
        for signum in wanted:
            self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.signum is not None:
            log.warning("%s again: stopping at once, without a checkpoint",
                        signal.Signals(signum).name)
            self.restore()
            signal.raise_signal(signum)
            return
        self.signum = signum
        log.warning("%s: stopping after this step, with a checkpoint (send it again to stop at "
                    "once)", signal.Signals(signum).name)

    def restore(self) -> None:
        """Put back the handlers this replaced."""
        for signum, previous in self._previous.items():
            signal.signal(signum, previous)
        self._previous.clear()

    def __exit__(self, *exc: object) -> None:
        self.restore()

    def exit(self) -> None:
        """After the stop's checkpoint: hand a submitit preemption to submitit (it requeues the
        job and exits), else exit with 128 + the signal, as the signal itself would have."""
        signum = self.signum
        if signum is None:
            return
        previous = self._previous.get(signum)
        self.restore()
        if signum not in (signal.SIGTERM, signal.SIGINT) and callable(previous):
            previous(signum, None)
        raise SystemExit(128 + signum)
