"""Run a set of processes as one graph: start, watch, respawn, and stop them all.

Plain Python (no rclpy). Every child runs in its own session so that a signal reaches
the whole process group (the PyPI ROS wheels re-execute each Python process once at
start-up, so the pid started is not always the one that runs). Nothing is left behind:
on the main process's exit, on Ctrl-C, or on an error, every group gets SIGINT, then
SIGTERM and SIGKILL after a grace period.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional, TextIO

from .restarts import DEFAULT_MAX_RESTARTS, DEFAULT_WINDOW_S, RestartBudget

# bringup's exit code when a node died more often than its restart budget allows (the
# optimiser's own codes are 0-3).
EXIT_NODE_DIED = 4


def _die_with_parent() -> None:
    """In the child before exec: SIGTERM it if the supervisor dies (even by SIGKILL), since its
    own session keeps it from any signal sent to the supervisor's group. Linux only."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGTERM, 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


@dataclass
class Child:
    name: str
    argv: List[str]
    log_path: str
    respawn: bool = False
    main: bool = False
    echo: bool = False  # copy its output to the console (the optimiser's progress)
    proc: Optional[subprocess.Popen] = None
    starts: int = 0
    budget: Optional[RestartBudget] = None
    _threads: List[threading.Thread] = field(default_factory=list)


class Supervisor:
    """Starts children, respawns those that ask for it, and stops everything at the end."""

    def __init__(
        self,
        children: List[Child],
        console: TextIO = sys.stdout,
        respawn_delay_s: float = 2.0,
        grace_s: float = 15.0,
        env: Optional[Dict[str, str]] = None,
        say: Optional[Callable[[str], None]] = None,
        max_restarts: int = DEFAULT_MAX_RESTARTS,
        restart_window_s: float = DEFAULT_WINDOW_S,
    ):
        if sum(c.main for c in children) != 1:
            raise ValueError('exactly one child must be the main one')
        self.children = children
        self.console = console
        self.respawn_delay_s = respawn_delay_s
        self.grace_s = grace_s
        self.env = dict(env if env is not None else os.environ)
        self.say = say or (lambda msg: print(f'[bringup] {msg}', file=console, flush=True))
        self._stopping = False
        self._interrupts = 0
        for c in children:
            c.budget = RestartBudget(c.name, max_restarts, restart_window_s)

    # -- starting ---------------------------------------------------------------------
    def _start(self, child: Child) -> None:
        os.makedirs(os.path.dirname(child.log_path) or '.', exist_ok=True)
        log = open(child.log_path, 'ab', buffering=0)
        child.proc = subprocess.Popen(
            child.argv,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            env=self.env,
            start_new_session=True,
            preexec_fn=_die_with_parent,
        )
        child.starts += 1
        t = threading.Thread(target=self._pump, args=(child, child.proc, log), daemon=True)
        t.start()
        child._threads.append(t)

    def _pump(self, child: Child, proc: subprocess.Popen, log) -> None:
        for line in iter(proc.stdout.readline, b''):
            log.write(line)
            child.budget.note_output(line.decode(errors='replace'))
            if child.echo:
                self.console.write(line.decode(errors='replace'))
                self.console.flush()
        log.close()

    # -- stopping ---------------------------------------------------------------------
    @staticmethod
    def _signal(child: Child, sig: int) -> None:
        if child.proc is None:
            return
        try:
            os.killpg(child.proc.pid, sig)
        except (ProcessLookupError, PermissionError):
            pass

    @staticmethod
    def _group_alive(child: Child) -> bool:
        if child.proc is None:
            return False
        try:
            os.killpg(child.proc.pid, 0)
            return True
        except (ProcessLookupError, PermissionError):
            return False

    def stop_all(self) -> None:
        """SIGINT every group, then SIGTERM, then SIGKILL; returns when none is left."""
        self._stopping = True
        for sig, wait_s in (
            (signal.SIGINT, self.grace_s),
            (signal.SIGTERM, 5.0),
            (signal.SIGKILL, 5.0),
        ):
            alive = [c for c in self.children if self._group_alive(c)]
            if not alive:
                break
            for c in alive:
                self._signal(c, sig)
            deadline = time.monotonic() + wait_s
            while time.monotonic() < deadline and any(self._group_alive(c) for c in alive):
                for c in alive:
                    if c.proc is not None:
                        c.proc.poll()
                time.sleep(0.1)
        for c in self.children:
            if c.proc is not None:
                try:
                    c.proc.wait(timeout=1)
                except subprocess.TimeoutExpired:
                    pass
            for t in c._threads:
                t.join(timeout=1)

    # -- running ----------------------------------------------------------------------
    def _on_sigint(self, signum, frame) -> None:
        self._interrupts += 1
        main = next(c for c in self.children if c.main)
        if signum == signal.SIGTERM:
            # A service manager or a test's teardown: stop now, every node cleanly.
            self.say('SIGTERM: stopping every node now')
            self._stopping = True
        elif self._interrupts == 1:
            self.say(
                'Ctrl-C: the campaign stops after the current trial (Ctrl-C again to stop now)'
            )
            self._signal(main, signal.SIGINT)
        else:
            self.say('second Ctrl-C: stopping every node now')
            self._stopping = True

    def run(self, main_timeout_s: Optional[float] = None) -> int:
        """Run until the main child exits (its exit code is returned) or a second Ctrl-C."""
        old_int = signal.signal(signal.SIGINT, self._on_sigint)
        old_term = signal.signal(signal.SIGTERM, self._on_sigint)
        main = next(c for c in self.children if c.main)
        next_respawn: Dict[str, float] = {}
        code = 1
        try:
            for c in self.children:
                self.say(f'starting {c.name}: {" ".join(c.argv)}')
                self._start(c)
            started = time.monotonic()
            while not self._stopping:
                rc = main.proc.poll()
                if rc is not None:
                    code = rc
                    break
                if main_timeout_s is not None and time.monotonic() - started > main_timeout_s:
                    self.say(f'the campaign ran past {main_timeout_s:.0f} s: stopping it')
                    code = 124
                    break
                now = time.monotonic()
                for c in self.children:
                    if c.main or c.proc is None or c.proc.poll() is None:
                        continue
                    if not c.respawn:
                        continue
                    if c.name not in next_respawn:
                        # Its output is read to the end first: the last error line is in it.
                        for t in c._threads:
                            t.join(timeout=2)
                        if not c.budget.exited(now):
                            self.say(
                                f'{c.budget.stop_message(c.proc.returncode)} (log {c.log_path})'
                            )
                            code = EXIT_NODE_DIED
                            self._stopping = True
                            break
                        next_respawn[c.name] = now + self.respawn_delay_s
                    if now >= next_respawn[c.name]:
                        self.say(
                            f'{c.budget.restart_message(c.proc.returncode)} (start '
                            f'{c.starts + 1}, log {c.log_path})'
                        )
                        del next_respawn[c.name]
                        self._start(c)
                time.sleep(0.2)
        finally:
            self.stop_all()
            signal.signal(signal.SIGINT, old_int)
            signal.signal(signal.SIGTERM, old_term)
        return code
