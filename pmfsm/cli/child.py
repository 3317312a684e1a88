"""`python -m pmfsm.cli.child PPID ARGS...`: run `pmfsm ARGS`, tied to its parent.

A Ray task of `pmfsm experiment run` (pmfsm.experiment.engine) starts each `pmfsm train` /
`pmfsm eval` through this module. On Linux the command asks the kernel for SIGTERM when the
task's process dies (prctl PR_SET_PDEATHSIG), so a training whose Ray worker was killed
checkpoints and exits instead of training on unseen; elsewhere it just runs. PPID is the
parent's pid: if the parent is already gone when the request is made, the command does not
start.
"""
from __future__ import annotations

import ctypes
import os
import signal
import sys

PR_SET_PDEATHSIG = 1  # linux/prctl.h


def main(argv: list[str]) -> int:
    parent, args = int(argv[0]), argv[1:]
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):  # not Linux: no watchdog
        pass
    if os.getppid() != parent:
        print("the Ray task that started this command is gone; not starting", file=sys.stderr)
        return 143
    from pmfsm.cli import main as pmfsm_main

    sys.argv = ["pmfsm", *args]
    return pmfsm_main(args)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
