"""The `urscript` backend: a UR5 controller over TCP (or the fake controller).

Two links, both plain TCP:
- to the controller's secondary client interface (port 30002): programs go out on it and the
  robot state comes back on it at 10 Hz (ur_state.py). A background thread keeps it
  connected, reconnecting with exponential backoff when it drops.
- from the robot to this PC (callback_port): each program connects back and reports
  "softbo started <id>" before its first move and "softbo arrived|home <id>" after its last.
  Each line is stamped with this PC's system clock when read; those are the MotionEvent stamps.

The arrival line is authoritative for the end of a motion; the state stream supervises it
(protective/emergency stop aborts at once). A state link that drops during a motion does not
abort it: the program runs on in the controller, and the arrival line still comes.
"""
from __future__ import annotations

import math
import selectors
import socket
import threading
import time
from dataclasses import dataclass
from typing import List, Optional

import numpy as np

from . import urscript
from .backend import Backend, BackendStatus, MotionAborted, MotionStamps, NotReady
from .geometry import Trajectory
from .ur_state import MSG_ROBOT_STATE, ProtocolError, RobotState, StreamDecoder, apply_robot_state


@dataclass(frozen=True)
class _Line:
    word: str          # started / arrived / home
    trial_id: int
    stamp_s: float     # PC system clock when read
    mono_s: float      # monotonic clock when read (to order it against state packets)


class URScriptBackend(Backend):
    PARAMETERS = {
        "robot_host": ("127.0.0.1", "IP address or host name of the UR controller (set it to your robot's; the default is the fake controller on this machine)"),
        "secondary_port": (30002, "TCP port of the controller's secondary client interface"),
        "pc_host": ("127.0.0.1", "IPv4 address of this PC as the robot sees it (set it for a real robot); each program "
                    "connects back to it to report start and arrival"),
        "callback_bind_host": ("0.0.0.0", "local address the callback server listens on"),
        "callback_port": (30010, "TCP port the callback server listens on (the program connects to it)"),
        "connect_timeout_s": (2.0, "timeout of one connection attempt to the controller, s"),
        "state_timeout_s": (1.0, "robot state older than this makes the backend not ready, s "
                            "(the controller sends it at 10 Hz)"),
        "start_timeout_s": (5.0, "a sent program must report 'started' within this, s"),
        "reconnect_backoff_initial_s": (0.5, "first wait before reconnecting after a drop, s; doubles"),
        "reconnect_backoff_max_s": (5.0, "longest wait between reconnection attempts, s"),
        "stop_deceleration_mm_s2": (1500.0, "deceleration of the stop program sent when a motion "
                                    "must be stopped by the PC (lost arrival, timeout), mm/s^2"),
    }

    def __init__(self, params: dict, frame_publisher=None, logger=None):
        self._log = logger
        self._p = {k: params.get(k, d) for k, (d, _) in self.PARAMETERS.items()}
        self._rotvec = [float(x) for x in params.get("tool_rotvec_rad", (0.0, math.pi, 0.0))]
        self._start_tol_mm = float(params.get("start_tolerance_mm", 5.0))
        self._callback = urscript.Callback(str(self._p["pc_host"]), int(self._p["callback_port"]))
        for key in ("connect_timeout_s", "state_timeout_s", "start_timeout_s",
                    "reconnect_backoff_initial_s", "reconnect_backoff_max_s", "stop_deceleration_mm_s2"):
            value = float(self._p[key])
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"urscript.{key} must be finite and > 0, got {value!r}")
            self._p[key] = value

        self._cond = threading.Condition()
        self._stop = threading.Event()
        self._sock: Optional[socket.socket] = None
        self._send_lock = threading.Lock()
        self._state = RobotState()
        self._state_time = -math.inf        # monotonic time of the last state message
        self._connected = False
        self._last_error = "not connected yet"
        self._lines: List[_Line] = []
        self._last_trial_id = 1

        self._server = socket.create_server(
            (str(self._p["callback_bind_host"]), int(self._p["callback_port"])), reuse_port=False)
        self._server.setblocking(False)
        self._threads = [threading.Thread(target=self._link_loop, name="ur-link", daemon=True),
                         threading.Thread(target=self._accept_loop, name="ur-callback", daemon=True)]
        for t in self._threads:
            t.start()

    # ---- logging --------------------------------------------------------------------------
    def _info(self, msg):
        if self._log:
            self._log.info(msg)

    def _warn(self, msg):
        if self._log:
            self._log.warning(msg)

    # ---- the state link -------------------------------------------------------------------
    def _link_loop(self):
        backoff = self._p["reconnect_backoff_initial_s"]
        host, port = str(self._p["robot_host"]), int(self._p["secondary_port"])
        while not self._stop.is_set():
            try:
                sock = socket.create_connection((host, port), timeout=self._p["connect_timeout_s"])
            except OSError as exc:
                with self._cond:
                    self._last_error = f"cannot connect to the controller at {host}:{port}: {exc}"
                self._stop.wait(backoff)
                backoff = min(2 * backoff, self._p["reconnect_backoff_max_s"])
                continue
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            sock.settimeout(self._p["state_timeout_s"])
            with self._cond:
                self._sock = sock
                self._connected = True
                self._cond.notify_all()
            self._info(f"connected to the controller at {host}:{port}")
            decoder = StreamDecoder()
            got_state = False
            try:
                while not self._stop.is_set():
                    try:
                        data = sock.recv(65536)
                    except socket.timeout:
                        continue      # staleness is judged in status()
                    if not data:
                        raise ConnectionError("the controller closed the connection")
                    for kind, body in decoder.feed(data):
                        if kind != MSG_ROBOT_STATE:
                            continue
                        with self._cond:
                            apply_robot_state(self._state, body)
                            self._state_time = time.monotonic()
                            self._cond.notify_all()
                        if not got_state:
                            got_state = True
                            backoff = self._p["reconnect_backoff_initial_s"]
            except (OSError, ConnectionError, ProtocolError) as exc:
                if not self._stop.is_set():
                    self._warn(f"link to the controller lost: {exc}; reconnecting")
                with self._cond:
                    self._last_error = f"connection to the controller lost: {exc}"
            finally:
                with self._cond:
                    self._connected = False
                    self._sock = None
                    self._cond.notify_all()
                try:
                    sock.close()
                except OSError:
                    pass
            self._stop.wait(backoff)
            backoff = min(2 * backoff, self._p["reconnect_backoff_max_s"])

    # ---- the callback server --------------------------------------------------------------
    def _accept_loop(self):
        # One thread for the listening socket and every connection: a line is stamped as soon
        # as it can be read, with no thread to start first (that costs milliseconds).
        sel = selectors.DefaultSelector()
        sel.register(self._server, selectors.EVENT_READ, None)
        buffers = {}
        try:
            while not self._stop.is_set():
                for key, _ in sel.select(timeout=0.2):
                    if key.fileobj is self._server:
                        try:
                            conn, _ = self._server.accept()
                        except OSError:
                            continue
                        conn.setblocking(False)
                        sel.register(conn, selectors.EVENT_READ, None)
                        buffers[conn] = b""
                        continue
                    conn = key.fileobj
                    try:
                        data = conn.recv(4096)
                    except BlockingIOError:
                        continue
                    except OSError:
                        data = b""
                    stamp, mono = time.time(), time.monotonic()
                    buf = buffers[conn] + data
                    while b"\n" in buf:
                        raw, buf = buf.split(b"\n", 1)
                        self._on_line(raw.decode(errors="replace").strip(), stamp, mono)
                    buffers[conn] = buf
                    if not data or len(buf) > 4096:
                        if buf:
                            self._warn("callback peer sent an unterminated or over-long line; closing it")
                        sel.unregister(conn)
                        del buffers[conn]
                        conn.close()
        except (OSError, ValueError):
            if not self._stop.is_set():
                raise
        finally:
            for conn in list(buffers):
                conn.close()
            sel.close()

    def _on_line(self, text: str, stamp: float, mono: float):
        parts = text.split()
        if (len(parts) != 3 or parts[0] != "softbo" or parts[1] not in ("started", "arrived", "home")
                or not parts[2].isdigit()):
            self._warn(f"ignoring unexpected callback line {text[:80]!r}")
            return
        with self._cond:
            self._lines.append(_Line(parts[1], int(parts[2]), stamp, mono))
            del self._lines[:-100]
            self._cond.notify_all()

    # ---- Backend --------------------------------------------------------------------------
    def _status_locked(self) -> BackendStatus:
        if not self._connected:
            return BackendStatus(False, f"not connected: {self._last_error}", transient=True)
        age = time.monotonic() - self._state_time
        if self._state.mode is None or age > self._p["state_timeout_s"]:
            return BackendStatus(False, "no fresh robot state from the controller", transient=True)
        reason = self._state.mode.not_ready_reason()
        return BackendStatus(not reason, reason)

    def status(self) -> BackendStatus:
        with self._cond:
            return self._status_locked()

    def now_s(self) -> float:
        return time.time()

    def tcp_position_mm(self) -> Optional[np.ndarray]:
        with self._cond:
            fresh = time.monotonic() - self._state_time <= self._p["state_timeout_s"]
            if not fresh or self._state.cartesian is None:
                return None
            return np.asarray(self._state.cartesian.pose[:3], dtype=float) * 1000.0

    def _send(self, text: str):
        with self._cond:
            sock = self._sock
        if sock is None:
            raise NotReady(f"not connected: {self._last_error}")
        try:
            with self._send_lock:
                sock.sendall(text.encode())
        except OSError as exc:
            raise NotReady(f"could not send the program: {exc}") from None

    def _find_line(self, word: str, trial_id: int) -> Optional[_Line]:
        for line in self._lines:
            if line.word == word and line.trial_id == trial_id:
                return line
        return None

    def _stop_robot(self, why: str):
        try:
            self._send(urscript.stop_program(self._p["stop_deceleration_mm_s2"]))
            self._warn(f"sent a stop program: {why}")
        except NotReady as exc:
            self._warn(f"could not send a stop program ({why}): {exc.reason}")

    def _run(self, kind: str, trajectory: Trajectory, trial_id: int, on_started, on_arrived,
             timeout_s: float) -> MotionStamps:
        text = urscript.program(kind, trial_id, trajectory, self._rotvec, self._callback,
                                self._start_tol_mm)
        end_word = urscript.ARRIVAL_WORD[kind]
        with self._cond:
            status = self._status_locked()
            if not status.ready:
                raise NotReady(status.reason)
            # Programs run one at a time: older reports can only confuse this one.
            self._lines.clear()
        self._send(text)
        sent_at = time.monotonic()

        # 1. the 'started' line
        with self._cond:
            deadline = sent_at + self._p["start_timeout_s"]
            while True:
                started = self._find_line("started", trial_id)
                if started:
                    break
                reason = self._stop_reason_locked()
                if reason:
                    raise NotReady(f"{reason} before the {kind} program started")
                left = deadline - time.monotonic()
                if left <= 0:
                    break
                self._cond.wait(min(left, 0.1))
        if not started:
            # It may still start late: make sure it does not.
            self._stop_robot("no 'started' report")
            raise NotReady(f"the {kind} program did not report 'started' within "
                           f"{self._p['start_timeout_s']:g} s (TCP not at the start point, the PC "
                           f"unreachable at {self._callback.host}:{self._callback.port}, or a "
                           f"controller error)")
        if on_started:
            on_started(started.stamp_s)

        # 2. the arrival line, supervised by the state stream
        with self._cond:
            deadline = time.monotonic() + timeout_s
            while True:
                arrived = self._find_line(end_word, trial_id)
                if arrived:
                    break
                reason = self._stop_reason_locked()
                if reason:
                    raise MotionAborted(reason)
                left = deadline - time.monotonic()
                if left <= 0:
                    break
                self._cond.wait(min(left, 0.1))
        if not arrived:
            self._stop_robot("motion timeout")
            raise MotionAborted(f"no arrival within {timeout_s:.2f} s (expected {trajectory.t_op_s:.2f} s)")
        if on_arrived:
            on_arrived(arrived.stamp_s)
        self._wait_program_end(arrived.mono_s)
        return MotionStamps(started.stamp_s, arrived.stamp_s)

    def _wait_program_end(self, after_mono: float):
        """Wait for a state packet newer than the arrival line saying no program runs.

        The script ends right after its arrival line, but the state stream says so only in
        its next packet (10 Hz); the next program must not be refused as "already running".
        """
        with self._cond:
            deadline = time.monotonic() + self._p["state_timeout_s"] + 0.5
            while True:
                mode = self._state.mode
                if self._state_time > after_mono and mode is not None and not mode.is_program_running:
                    return
                left = deadline - time.monotonic()
                if left <= 0:
                    self._warn("the controller still reports a running program after the arrival")
                    return
                self._cond.wait(min(left, 0.05))

    def _stop_reason_locked(self) -> str:
        """A stop seen in fresh state; '' otherwise (a dropped link is not a stop)."""
        mode = self._state.mode
        if mode is None or not self._connected:
            return ""
        if mode.is_emergency_stopped:
            return "emergency stop"
        if mode.is_protective_stopped:
            return "protective stop"
        return ""

    def run_motion(self, trajectory, trial_id, on_started, on_arrived, timeout_s):
        self._last_trial_id = int(trial_id)
        return self._run(urscript.TRIAL, trajectory, trial_id, on_started, on_arrived, timeout_s)

    def go_home(self, trajectory, timeout_s):
        # The return carries the id of the trial it follows (1 before any trial), for the logs.
        return self._run(urscript.HOME, trajectory, self._last_trial_id, None, None, timeout_s)

    def wait_for_settle(self, done: threading.Event, timeout_s: float) -> bool:
        return done.wait(timeout_s)

    def settle_home(self, duration_s: float) -> None:
        self._stop.wait(max(0.0, duration_s))

    def close(self) -> None:
        if self._stop.is_set():
            return
        self._stop.set()
        try:
            self._server.close()
        except OSError:
            pass
        with self._cond:
            sock = self._sock
        if sock is not None:
            try:
                sock.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
        for t in self._threads:
            t.join(timeout=2.0)
