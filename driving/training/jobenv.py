"""Environment variables that a run sets for itself without leaking into the next run.

A launcher may run several jobs one after another in one process (Hydra's basic launcher;
joblib's loky workers are reused across jobs). A run that set `os.environ.setdefault(...)`
would hand its value to every later job in that process, which then silently ignored its
own setting. `set_for_job` remembers what it set: a value someone else put there (the user's
`WANDB_MODE=offline` in the shell, a test's monkeypatch) still wins, while a value an
earlier job set is replaced or removed.
"""

from __future__ import annotations

import os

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
