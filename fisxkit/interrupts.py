"""SIGINT and SIGTERM end a run the same way: the run stops between two steps, ``run.json``
records it as interrupted (its checkpoint resumes), and the process exits 128 + the signal
number (130 for Ctrl-C, 143 for SIGTERM). Signals after the first are ignored while that
cleanup runs, so the record is always written and the exit status stays the first signal's
(SIGKILL still ends a stuck process)."""
from __future__ import annotations

import signal
import threading

NAMES = {signal.SIGINT: "Ctrl-C (SIGINT)", signal.SIGTERM: "SIGTERM"}


class Interrupted(KeyboardInterrupt):
    def __init__(self, signum):
        super().__init__(signum)
        self.signum = signum
        self.exit_code = 128 + signum

    def __str__(self):
        return f"interrupted by {NAMES.get(self.signum, f'signal {self.signum}')}"


def install():
    """Handle SIGINT and SIGTERM in this (main) thread as described above."""
    if threading.current_thread() is not threading.main_thread():
        return

    def handler(signum, frame):
        for sig in NAMES:  # from now on the system discards them: nothing is left pending at exit
            signal.signal(sig, signal.SIG_IGN)
        raise Interrupted(signum)

    for sig in NAMES:
        signal.signal(sig, handler)
