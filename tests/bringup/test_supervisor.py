"""The supervisor starts, respawns and stops real processes, and leaves none behind."""
import io
import os
import signal
import sys
import threading
import time

from softbo_bringup.graph import build_graph, format_param, ros_args
from softbo_bringup.supervisor import Child, Supervisor

PY = sys.executable


def _script(tmp_path, name, body):
    path = tmp_path / name
    path.write_text(body)
    return [PY, str(path)]


def _alive(pid):
    try:
        os.kill(pid, 0)
        return True
    except ProcessLookupError:
        return False


def test_main_exit_stops_the_others_and_nothing_is_left(tmp_path):
    # The "node" forks a grandchild, as the ROS wheels' re-exec does: it must die too.
    node = _script(tmp_path, "node.py", (
        "import os, subprocess, sys, time\n"
        f"p = subprocess.Popen([{PY!r}, '-c', 'import time; time.sleep(600)'])\n"
        f"open({str(tmp_path / 'grandchild.pid')!r}, 'w').write(str(p.pid))\n"
        "print('node up', flush=True); time.sleep(600)\n"))
    main = _script(tmp_path, "main.py", "import time; print('trial 1', flush=True); time.sleep(1.5)\n")
    out = io.StringIO()
    sup = Supervisor([Child("node", node, str(tmp_path / "node.log"), respawn=True),
                      Child("main", main, str(tmp_path / "main.log"), main=True, echo=True)],
                     console=out, grace_s=3)
    assert sup.run() == 0
    assert "trial 1" in out.getvalue()
    grandchild = int((tmp_path / "grandchild.pid").read_text())
    assert not _alive(grandchild)
    assert all(c.proc.poll() is not None for c in sup.children)
    assert "node up" in (tmp_path / "node.log").read_text()


def test_a_dead_node_is_restarted(tmp_path):
    flaky = _script(tmp_path, "flaky.py", "print('flaky up', flush=True)\nraise SystemExit(3)\n")
    main = _script(tmp_path, "main.py", "import time; time.sleep(4)\n")
    out = io.StringIO()
    sup = Supervisor([Child("flaky", flaky, str(tmp_path / "flaky.log"), respawn=True),
                      Child("main", main, str(tmp_path / "main.log"), main=True)],
                     console=out, respawn_delay_s=0.5, grace_s=3)
    assert sup.run() == 0
    flaky_child = sup.children[0]
    assert flaky_child.starts >= 3
    assert "flaky exited with code 3: restarting it" in out.getvalue()
    assert (tmp_path / "flaky.log").read_text().count("flaky up") == flaky_child.starts


def test_exit_code_of_the_main_child_is_returned(tmp_path):
    main = _script(tmp_path, "main.py", "raise SystemExit(7)\n")
    sup = Supervisor([Child("main", main, str(tmp_path / "m.log"), main=True)], console=io.StringIO())
    assert sup.run() == 7


def test_first_ctrl_c_goes_to_the_main_child_only(tmp_path):
    # The main child finishes its "trial" on SIGINT and exits 0; the node keeps running until then.
    main = _script(tmp_path, "main.py", (
        "import signal, sys, time\n"
        "stop = []\n"
        "signal.signal(signal.SIGINT, lambda *a: stop.append(1))\n"
        "print('ready', flush=True)\n"
        "while not stop: time.sleep(0.05)\n"
        "print('finished current trial', flush=True)\n"))
    node = _script(tmp_path, "node.py", "import time; time.sleep(600)\n")
    out = io.StringIO()
    sup = Supervisor([Child("node", node, str(tmp_path / "n.log")),
                      Child("main", main, str(tmp_path / "m.log"), main=True, echo=True)],
                     console=out, grace_s=3)

    def interrupt():
        deadline = time.monotonic() + 20
        while "ready" not in out.getvalue() and time.monotonic() < deadline:
            time.sleep(0.05)
        os.kill(os.getpid(), signal.SIGINT)
    threading.Thread(target=interrupt, daemon=True).start()
    assert sup.run() == 0
    assert "finished current trial" in out.getvalue()
    assert "stops after the current trial" in out.getvalue()
    assert sup.children[0].proc.poll() is not None


def test_graph_swaps_the_backend_with_one_argument():
    sim = {s.name: s for s in build_graph("mujoco", run_dir="/tmp/r")}
    real = {s.name: s for s in build_graph("urscript", run_dir="/tmp/r")}
    assert sim["driver"].parameters["backend"] == "mujoco"
    assert real["driver"].parameters["backend"] == "urscript"
    assert set(sim) == set(real) == {"driver", "camera", "optimize"}
    assert sim["optimize"].main and sim["optimize"].parameters["bag_path"] == "/tmp/r/bag"
    with_fake = {s.name: s for s in build_graph("urscript", fake_controller=True)}
    assert "fake_controller" in with_fake and not with_fake["fake_controller"].ros_node
    try:
        build_graph("gazebo")
    except ValueError as e:
        assert "mujoco" in str(e) and "urscript" in str(e)
    else:
        raise AssertionError("an unknown backend was accepted")


def test_ros_args_put_overrides_after_the_shared_file():
    spec = build_graph("mujoco", run_dir="/tmp/r b", optimize_parameters={"max_trials": 5})[-1]
    args = ros_args(spec, "/x/p.yaml")
    assert args[:4] == ["--ros-args", "-r", "__node:=optimize", "--params-file"]
    assert args.index("/x/p.yaml") < args.index("max_trials:=5")
    assert "bag_path:='/tmp/r b/bag'" in args
    assert format_param(True) == "true" and format_param(0.5) == "0.5"


def test_overrides_beat_the_shared_file_for_a_real_node(tmp_path):
    """What bringup gives a node on top of the shared file is what the node sees."""
    import subprocess
    import yaml
    from softbo_bringup.graph import NodeSpec, override_yaml
    shared = tmp_path / "shared.yaml"
    shared.write_text(yaml.safe_dump({"/**": {"ros__parameters": {"x": 1}},
                                      "probe": {"ros__parameters": {"x": 150, "y": "file"}}}))
    spec = NodeSpec("none", "none", "probe", {"x": 3})
    override = tmp_path / "override.yaml"
    override.write_text(override_yaml(spec))
    probe = ("import rclpy, sys\nfrom rclpy.node import Node\nrclpy.init(args=sys.argv)\n"
             "n = Node('probe')\nprint(n.declare_parameter('x', 0).value, n.declare_parameter('y', '').value)\n")
    out = subprocess.run([PY, "-c", probe] + ros_args(spec, str(shared), str(override)),
                         capture_output=True, text=True, timeout=60)
    assert out.stdout.split() == ["3", "file"], out.stdout + out.stderr


def test_graph_gets_the_large_frames_fastdds_profile_unless_one_is_set():
    from softbo_bringup.graph import large_frames_env

    env = large_frames_env({'RMW_IMPLEMENTATION': 'rmw_fastrtps_cpp'})
    profile = env['FASTRTPS_DEFAULT_PROFILES_FILE']
    assert profile.endswith('share/softbo_camera/config/fastdds_large_frames.xml')
    with open(profile) as f:
        assert '<segment_size>16777216</segment_size>' in f.read()
    assert large_frames_env({}) == env  # Fast DDS is the default RMW
    assert large_frames_env({'FASTRTPS_DEFAULT_PROFILES_FILE': '/lab/own.xml'}) == {}
    assert large_frames_env({'RMW_IMPLEMENTATION': 'rmw_cyclonedds_cpp'}) == {}
