"""pmfsm.cli.child: a run's command is tied to the Ray task's process."""
import os
import signal
import subprocess
import sys
import time

from pmfsm.cli import child


def test_a_command_whose_parent_is_gone_does_not_start(capsys):
    assert child.main([str(os.getppid() + 999999), "compile", "--help"]) == 143
    assert "not starting" in capsys.readouterr().err


def test_the_command_gets_sigterm_when_its_parent_dies(tmp_path):
    # parent: starts `pmfsm.cli.child <its pid> ...` around a command that waits, then is
    # killed with SIGKILL (as Ray kills a worker); the child must end by SIGTERM
    marker = tmp_path / "pid"
    waiter = ("import os, sys, time, pmfsm.cli.child as c, pmfsm.cli as cli;"
              "cli.main = lambda args: (open(sys.argv[-1], 'w').write(str(os.getpid())),"
              " time.sleep(60));"
              "sys.exit(c.main(sys.argv[1:]))")
    parent_code = (f"import os, subprocess, sys, time;"
                   f"subprocess.Popen([sys.executable, '-c', {waiter!r}, str(os.getpid()), "
                   f"'wait', {str(marker)!r}]); time.sleep(60)")
    parent = subprocess.Popen([sys.executable, "-c", parent_code])
    deadline = time.monotonic() + 60
    while not (marker.exists() and marker.read_text()):
        assert time.monotonic() < deadline and parent.poll() is None
        time.sleep(0.1)
    pid = int(marker.read_text())
    parent.send_signal(signal.SIGKILL)
    parent.wait()
    while time.monotonic() < deadline:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            break  # gone (SIGTERM's default action ends the sleeping command)
        time.sleep(0.1)
    else:
        os.kill(pid, signal.SIGKILL)
        raise AssertionError("the command outlived its parent")
