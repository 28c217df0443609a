"""The fake controller's sockets: the secondary interface (programs in, robot state out) and a control port.

- secondary port: every client gets a VERSION message, then ROBOT_STATE at state_hz (10 Hz
  like a real controller's secondary interface); text it sends is collected into programs
  (`def ...:` to its matching `end`), parsed by script_parser and run by a Runner. A new
  program replaces the running one, as on a real controller. Anything that does not parse is
  rejected, logged and recorded; nothing of it runs.
- control port: one command a line, one JSON answer a line (see COMMANDS).
"""
from __future__ import annotations

import json
import socket
import threading
import time
from typing import List, Optional

from . import wire
from .robot import Robot
from .runner import Runner, program_id
from .script_ext import parse_any
from .script_parser import ScriptError, parse  # noqa: F401 (parse: the movel subset's parser)
from .servo_runner import ServoRunner

MAX_PROGRAM_BYTES = 64 * 1024
COMMANDS = ("status | programs | protective_stop | emergency_stop | clear | drop [seconds] | "
            "late <seconds> | speed <fraction 0..1> | forge | quit")


class FakeController:
    def __init__(self, host: str = "127.0.0.1", secondary_port: int = 30002, control_port: int = 30020,
                 tcp_mm=(250.0, -400.0, 150.0), rotvec_rad=(0.0, 3.141592653589793, 0.0),
                 state_hz: float = 10.0, log=None, tick_s: float = 0.008, speed_fraction: float = 1.0):
        self._log_fn = log or (lambda msg: print(f"[fake_controller] {msg}", flush=True))
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self.robot = Robot(tuple(float(c) / 1000.0 for c in tcp_mm), rotvec_rad)
        self.robot.set_speed_fraction(speed_fraction)
        self.tick_s = float(tick_s)
        self.late_s = 0.0
        self.forge = False
        self._forge_count = 0
        self.programs: List[dict] = []
        self._clients: List[socket.socket] = []
        self._refuse_until = 0.0
        self._runner: Optional[threading.Thread] = None
        self._cancel = threading.Event()
        self._t0 = time.monotonic()
        self._period = 1.0 / state_hz
        self._secondary = socket.create_server((host, secondary_port))
        self._control = socket.create_server((host, control_port))
        for s in (self._secondary, self._control):
            s.settimeout(0.2)
        self.secondary_port = self._secondary.getsockname()[1]
        self.control_port = self._control.getsockname()[1]
        self._threads = [threading.Thread(target=f, daemon=True, name=n) for f, n in (
            (self._accept_secondary, "fake-secondary"), (self._accept_control, "fake-control"),
            (self._stream_state, "fake-state"))]

    def log(self, msg: str):
        self._log_fn(msg)

    def start(self) -> "FakeController":
        for t in self._threads:
            t.start()
        return self

    def close(self):
        self._stop.set()
        self._cancel.set()
        for s in [self._secondary, self._control] + list(self._clients):
            try:
                s.close()
            except OSError:
                pass
        for t in self._threads:
            t.join(timeout=2.0)

    @property
    def tcp_mm(self):
        return [c * 1000.0 for c in self.robot.position_m]

    # ---- robot state out ----------------------------------------------------------------------
    def _packet(self) -> bytes:
        r = self.robot
        with r.lock:
            mode = wire.ModeFields(
                timestamp_us=int((time.monotonic() - self._t0) * 1e6),
                emergency_stopped=r.emergency_stopped, protective_stopped=r.protective_stopped,
                program_running=r.program_running, target_speed_fraction=r.speed_fraction,
                speed_scaling=r.speed_fraction)
            pose = r.pose()
        return wire.robot_state_message(mode, pose)

    def _stream_state(self):
        next_t = time.monotonic()
        while not self._stop.is_set():
            packet = self._packet()
            with self._lock:
                clients = list(self._clients)
            for c in clients:
                try:
                    c.sendall(packet)
                except OSError:
                    self._drop_client(c)
            next_t += self._period
            self._stop.wait(max(0.0, next_t - time.monotonic()))

    def _drop_client(self, c: socket.socket):
        with self._lock:
            if c in self._clients:
                self._clients.remove(c)
        try:
            c.close()
        except OSError:
            pass

    # ---- programs in --------------------------------------------------------------------------
    def _accept_secondary(self):
        while not self._stop.is_set():
            try:
                conn, addr = self._secondary.accept()
            except socket.timeout:
                continue
            except OSError:
                return
            if time.monotonic() < self._refuse_until:
                conn.close()
                continue
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            try:
                conn.sendall(wire.version_message())
            except OSError:
                conn.close()
                continue
            with self._lock:
                self._clients.append(conn)
            self.log(f"client connected from {addr[0]}:{addr[1]}")
            threading.Thread(target=self._read_programs, args=(conn,), daemon=True).start()

    def _read_programs(self, conn: socket.socket):
        buf, current, depth = b"", [], 0
        conn.settimeout(0.5)
        while not self._stop.is_set():
            try:
                data = conn.recv(65536)
            except socket.timeout:
                continue
            except OSError:
                break
            if not data:
                break
            buf += data
            while b"\n" in buf:
                raw, buf = buf.split(b"\n", 1)
                line = raw.decode(errors="replace")
                words = line.split()
                if not current and (not words or words[0] != "def"):
                    if words:
                        self._record(line + "\n", False, "script text outside a def ... end program")
                    continue
                current.append(line)
                # A block opens with a line `def|if|while ...:` and closes with `end`.
                if words and words[0] in ("def", "if", "while") and line.rstrip().endswith(":"):
                    depth += 1
                elif words == ["end"]:
                    depth -= 1
                if depth == 0:
                    self._on_program("\n".join(current) + "\n")
                    current = []
                elif sum(len(x) for x in current) > MAX_PROGRAM_BYTES:
                    self._record("\n".join(current)[:1000], False, "program too long")
                    current, depth = [], 0
        self._drop_client(conn)

    def _record(self, text: str, accepted: bool, reason: str = "", **extra) -> dict:
        entry = dict(text=text, accepted=accepted, reason=reason, received_s=time.time(), **extra)
        with self._lock:
            self.programs.append(entry)
        if accepted:
            self.log(f"accepted program {extra.get('name')}")
        else:
            self.log(f"REJECTED program: {reason}")
        return entry

    def _on_program(self, text: str):
        try:
            prog, flavour = parse_any(text)
        except ScriptError as exc:
            self._record(text, False, str(exc))
            return
        kind, trial_id = program_id(prog.name) or (prog.name, 0)
        entry = self._record(text, True, name=prog.name, kind=kind, trial_id=trial_id)
        # A new program replaces the running one, as on a real controller.
        with self._lock:
            runner, self._runner = self._runner, None
            self._cancel.set()
        if runner is not None:
            runner.join(timeout=2.0)
        with self._lock:
            self._cancel = threading.Event()
            cancel = self._cancel
            if self.robot.stop_reason():
                entry["outcome"] = "not run: robot stopped"
                self.log("program not run: the robot is stopped")
                return
            late, self.late_s = self.late_s, 0.0
            forge, self.forge = self.forge, False
            self._forge_count += 1
            self.robot.program_running = True
            runner_class = ServoRunner if flavour == "servo" else Runner
            run = runner_class(self.robot, prog, entry, cancel, self.tick_s, self.log, late_s=late,
                               forge=forge, forge_seed=self._forge_count)
            self._runner = threading.Thread(target=self._play, args=(run, cancel), daemon=True)
            self._runner.start()

    def _play(self, run: Runner, cancel: threading.Event):
        try:
            run.run()
        finally:
            with self._lock:
                if not cancel.is_set() or self._runner is None:
                    self.robot.program_running = False

    # ---- control ------------------------------------------------------------------------------
    def command(self, line: str) -> dict:
        parts = line.split()
        if not parts:
            return {"ok": False, "error": "empty command"}
        cmd, args = parts[0], parts[1:]
        r = self.robot
        with self._lock:
            if cmd == "status":
                with r.lock:
                    return {"ok": True, "tcp_mm": self.tcp_mm, "protective_stopped": r.protective_stopped,
                            "emergency_stopped": r.emergency_stopped, "program_running": r.program_running,
                            "speed_fraction": r.speed_fraction, "speed_mm_s": r.speed_m_s * 1000.0,
                            "clients": len(self._clients), "programs": len(self.programs)}
            if cmd == "programs":
                return {"ok": True, "programs": list(self.programs)}
            if cmd in ("protective_stop", "emergency_stop"):
                with r.lock:
                    setattr(r, cmd.replace("_stop", "_stopped"), True)
                    r.halt()
                self.log(f"{cmd.replace('_', ' ').upper()} injected")
                return {"ok": True}
            if cmd == "clear":
                with r.lock:
                    r.protective_stopped = r.emergency_stopped = False
                self.log("stops cleared")
                return {"ok": True}
            if cmd == "late":
                if len(args) != 1:
                    return {"ok": False, "error": "usage: late <seconds>"}
                self.late_s = float(args[0])
                return {"ok": True}
            if cmd == "speed":
                if len(args) != 1:
                    return {"ok": False, "error": "usage: speed <fraction 0..1>"}
                r.set_speed_fraction(float(args[0]))
                self.log(f"speed slider at {100 * r.speed_fraction:g} %")
                return {"ok": True}
            if cmd == "forge":
                self.forge = True
                return {"ok": True}
            if cmd == "quit":
                self._stop.set()
                return {"ok": True}
            if cmd != "drop":
                return {"ok": False, "error": f"unknown command {cmd!r}; commands: {COMMANDS}"}
            seconds = float(args[0]) if args else 0.0
            self._refuse_until = time.monotonic() + seconds
            clients = list(self._clients)
        # drop: outside the lock (closing may wake other threads that take it)
        for c in clients:
            try:
                c.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            self._drop_client(c)
        self.log(f"dropped {len(clients)} connection(s); refusing new ones for {seconds:g} s")
        return {"ok": True, "dropped": len(clients)}

    def _accept_control(self):
        while not self._stop.is_set():
            try:
                conn, _ = self._control.accept()
            except socket.timeout:
                continue
            except OSError:
                return
            threading.Thread(target=self._serve_control, args=(conn,), daemon=True).start()

    def _serve_control(self, conn: socket.socket):
        with conn, conn.makefile("rwb") as f:
            for raw in f:
                try:
                    answer = self.command(raw.decode(errors="replace").strip())
                except (ValueError, IndexError) as exc:
                    answer = {"ok": False, "error": str(exc)}
                f.write((json.dumps(answer) + "\n").encode())
                f.flush()

    def wait(self):
        while not self._stop.wait(0.2):
            pass
