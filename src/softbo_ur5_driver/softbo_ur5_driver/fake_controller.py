"""A fake UR controller on 127.0.0.1, for tests and for anyone without a robot.

It speaks the part of the controller's protocol the urscript backend uses:
- secondary port: accepts programs (text, `def ...` to `end`), parses them strictly as the
  subset softbo generates (anything else is rejected, logged and recorded; nothing moves),
  and streams ROBOT_STATE packets (ROBOT_MODE_DATA + CARTESIAN_INFO) at 10 Hz to every client;
- plays accepted programs out in real time with the exact trapezoid/triangle profile, refusing
  to move when the TCP is not at the program's start point, as the generated script does;
- connects back to the PC like the script and sends its `softbo started/arrived/home` lines;
- control port: one command a line, one JSON answer a line:
  status | programs | protective_stop | emergency_stop | clear | drop [seconds] |
  late <seconds> | quit
"""
from __future__ import annotations

import argparse
import json
import math
import socket
import sys
import threading
import time
from typing import List, Optional

import numpy as np

from . import urscript
from .geometry import Trajectory
from .ur_state import (ROBOT_MODE_RUNNING, CartesianInfo, RobotModeData, encode_robot_state,
                       encode_version_message)

MAX_PROGRAM_BYTES = 64 * 1024


class FakeController:
    def __init__(self, host: str = "127.0.0.1", secondary_port: int = 30002, control_port: int = 30020,
                 tcp_mm=(250.0, -400.0, 150.0), rotvec_rad=(0.0, math.pi, 0.0), state_hz: float = 10.0,
                 log=None):
        self._log_fn = log or (lambda msg: print(f"[fake_controller] {msg}", flush=True))
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self.tcp_mm = np.asarray(tcp_mm, dtype=float)
        self.rotvec = tuple(float(r) for r in rotvec_rad)
        self.protective_stopped = False
        self.emergency_stopped = False
        self.program_running = False
        self.late_s = 0.0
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

    # ---- robot state ----------------------------------------------------------------------
    def mode_data(self) -> RobotModeData:
        with self._lock:
            return RobotModeData(
                timestamp=int((time.monotonic() - self._t0) * 1e6), is_robot_power_on=True,
                is_emergency_stopped=self.emergency_stopped,
                is_protective_stopped=self.protective_stopped,
                is_program_running=self.program_running, robot_mode=ROBOT_MODE_RUNNING)

    def _packet(self) -> bytes:
        with self._lock:
            pose = tuple(float(c) / 1000.0 for c in self.tcp_mm) + self.rotvec
        # An unknown sub-package (joint data, type 1) in between, as a real controller sends.
        return encode_robot_state(self.mode_data(), CartesianInfo(pose),
                                  extra_subpackages=[(1, bytes(6 * 41))])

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

    # ---- secondary interface: programs in --------------------------------------------------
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
                conn.sendall(encode_version_message())
            except OSError:
                conn.close()
                continue
            with self._lock:
                self._clients.append(conn)
            self.log(f"client connected from {addr[0]}:{addr[1]}")
            threading.Thread(target=self._read_programs, args=(conn,), daemon=True).start()

    def _read_programs(self, conn: socket.socket):
        buf, current = b"", []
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
                if not current and not line.startswith("def "):
                    if line.strip():
                        self._record(line + "\n", False, "script text outside a def ... end program")
                    continue
                current.append(line)
                if line == "end":
                    self._on_program("\n".join(current) + "\n")
                    current = []
                elif sum(len(x) for x in current) > MAX_PROGRAM_BYTES:
                    self._record("\n".join(current)[:1000], False, "program too long")
                    current = []
        self._drop_client(conn)

    def _record(self, text: str, accepted: bool, reason: str = "", **extra) -> dict:
        entry = dict(text=text, accepted=accepted, reason=reason, received_s=time.time(), **extra)
        with self._lock:
            self.programs.append(entry)
        if accepted:
            self.log(f"accepted {extra.get('kind')} program {extra.get('trial_id')}")
        else:
            self.log(f"REJECTED program: {reason}")
        return entry

    def _on_program(self, text: str):
        try:
            parsed = urscript.parse_program(text)
        except urscript.ProgramRejected as exc:
            try:
                decel = urscript.parse_stop_program(text)
            except urscript.ProgramRejected:
                self._record(text, False, str(exc))
                return
            self._record(text, True, kind=urscript.STOP, trial_id=0)
            self._replace_runner(None)
            self.log(f"stopped (stopl {decel:g} m/s^2)")
            return
        entry = self._record(text, True, kind=parsed.kind, trial_id=parsed.trial_id)
        self._replace_runner(parsed, entry)

    def _replace_runner(self, parsed, entry=None):
        # A new program replaces the running one, as on a real controller.
        if self._runner is not None:
            self._cancel.set()
            self._runner.join(timeout=2.0)
        self._cancel = threading.Event()
        if parsed is None:
            return
        with self._lock:
            if self.protective_stopped or self.emergency_stopped:
                entry["outcome"] = "not run: robot stopped"
                self.log("program not run: the robot is stopped")
                return
            self.program_running = True
        self._runner = threading.Thread(target=self._run, args=(parsed, entry, self._cancel), daemon=True)
        self._runner.start()

    # ---- playing a program out --------------------------------------------------------------
    def _stopped(self, cancel: threading.Event) -> str:
        with self._lock:
            if self.emergency_stopped:
                return "emergency stop"
            if self.protective_stopped:
                return "protective stop"
        if cancel.is_set() or self._stop.is_set():
            return "replaced"
        return ""

    def _run(self, prog: urscript.ParsedProgram, entry: dict, cancel: threading.Event):
        sock = None
        try:
            with self._lock:
                here = self.tcp_mm.copy()
            start = np.asarray(prog.start_pose[:3]) * 1000.0
            if np.linalg.norm(here - start) > prog.start_tolerance_m * 1000.0:
                entry["outcome"] = "halted: TCP not at the start point"
                self.log(f"textmsg: softbo: TCP not at the start point, {prog.kind} {prog.trial_id} not run")
                return
            try:
                sock = socket.create_connection((prog.callback_host, prog.callback_port), timeout=1.0)
            except OSError as exc:
                entry["outcome"] = f"halted: cannot reach the PC ({exc})"
                self.log(f"textmsg: softbo: cannot reach the PC, {prog.kind} {prog.trial_id} not run")
                return
            sock.sendall(f"softbo started {prog.trial_id}\n".encode())
            for pose, a, v in prog.moves:
                with self._lock:
                    here = self.tcp_mm.copy()
                target = np.asarray(pose[:3]) * 1000.0
                if np.linalg.norm(target - here) < 1e-9:
                    continue
                traj = Trajectory(np.stack([here, target]), v * 1000.0, a * 1000.0)
                t0 = time.monotonic()
                while True:
                    t = time.monotonic() - t0
                    with self._lock:
                        self.tcp_mm = traj.position_mm(t)
                    why = self._stopped(cancel)
                    if why:
                        entry["outcome"] = f"stopped: {why}"
                        self.log(f"program {prog.kind} {prog.trial_id} stopped: {why}")
                        return
                    if t >= traj.t_op_s:
                        break
                    time.sleep(min(0.002, max(0.0, traj.t_op_s - t)))
            with self._lock:
                late, self.late_s = self.late_s, 0.0
            if late > 0:
                self.log(f"answering {late:g} s late")
                deadline = time.monotonic() + late
                while time.monotonic() < deadline:
                    if self._stopped(cancel):
                        entry["outcome"] = "stopped while late"
                        return
                    time.sleep(0.01)
            sock.sendall(f"softbo {urscript.ARRIVAL_WORD[prog.kind]} {prog.trial_id}\n".encode())
            entry["outcome"] = "done"
        except OSError as exc:
            entry["outcome"] = f"callback link failed: {exc}"
        finally:
            if sock is not None:
                sock.close()
            with self._lock:
                self.program_running = False

    # ---- control ------------------------------------------------------------------------------
    def command(self, line: str) -> dict:
        parts = line.split()
        if not parts:
            return {"ok": False, "error": "empty command"}
        cmd, args = parts[0], parts[1:]
        with self._lock:
            if cmd == "status":
                return {"ok": True, "tcp_mm": self.tcp_mm.tolist(), "protective_stopped": self.protective_stopped,
                        "emergency_stopped": self.emergency_stopped, "program_running": self.program_running,
                        "clients": len(self._clients), "programs": len(self.programs)}
            if cmd == "programs":
                return {"ok": True, "programs": list(self.programs)}
            if cmd == "protective_stop":
                self.protective_stopped = True
                self.log("PROTECTIVE STOP injected")
                return {"ok": True}
            if cmd == "emergency_stop":
                self.emergency_stopped = True
                self.log("EMERGENCY STOP injected")
                return {"ok": True}
            if cmd == "clear":
                self.protective_stopped = self.emergency_stopped = False
                self.log("stops cleared")
                return {"ok": True}
            if cmd == "drop":
                seconds = float(args[0]) if args else 0.0
                self._refuse_until = time.monotonic() + seconds
                clients = list(self._clients)
            elif cmd == "late":
                if len(args) != 1:
                    return {"ok": False, "error": "usage: late <seconds>"}
                self.late_s = float(args[0])
                return {"ok": True}
            elif cmd == "quit":
                self._stop.set()
                return {"ok": True}
            else:
                return {"ok": False, "error": f"unknown command {cmd!r}"}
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


def control(port: int, command: str, host: str = "127.0.0.1", timeout_s: float = 5.0) -> dict:
    """Send one command to a fake controller's control port; its JSON answer."""
    with socket.create_connection((host, port), timeout=timeout_s) as s, s.makefile("rwb") as f:
        f.write((command + "\n").encode())
        f.flush()
        line = f.readline()
    if not line:
        raise ConnectionError("fake controller closed the control connection")
    return json.loads(line)


def _triple(text: str):
    vals = [float(x) for x in text.split(",")]
    if len(vals) != 3 or not all(math.isfinite(v) for v in vals):
        raise argparse.ArgumentTypeError(f"expected three finite numbers x,y,z, got {text!r}")
    return vals


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="fake_controller", description=__doc__.split("\n\n")[0])
    ap.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    ap.add_argument("--secondary-port", type=int, default=30002, help="program/state port (0: any free)")
    ap.add_argument("--control-port", type=int, default=30020, help="control port (0: any free)")
    ap.add_argument("--tcp-mm", type=_triple, default=[250.0, -400.0, 150.0],
                    help="initial TCP position x,y,z in mm (put it at the driver's P_S)")
    ap.add_argument("--rotvec-rad", type=_triple, default=[0.0, math.pi, 0.0],
                    help="initial tool rotation vector, rad")
    ap.add_argument("--state-hz", type=float, default=10.0, help="robot-state rate, Hz (real: 10)")
    args = ap.parse_args(argv)
    if not (math.isfinite(args.state_hz) and 0 < args.state_hz <= 1000):
        ap.error("--state-hz must be in (0, 1000]")
    try:
        fake = FakeController(args.host, args.secondary_port, args.control_port, args.tcp_mm,
                              args.rotvec_rad, args.state_hz).start()
    except OSError as exc:
        print(f"fake_controller: cannot listen: {exc}", file=sys.stderr)
        return 1
    print(json.dumps({"listening": args.host, "secondary_port": fake.secondary_port,
                      "control_port": fake.control_port}), flush=True)
    try:
        fake.wait()
    except KeyboardInterrupt:
        pass
    finally:
        fake.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
