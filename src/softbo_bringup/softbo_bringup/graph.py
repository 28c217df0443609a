"""The softbo graph as data: which executables run, under which names, with which parameters.

Both entry points read this: the `bringup` executable (which needs nothing but the packages)
and `launch/softbo.launch.py` (for ROS 2 installs that have `ros2 launch`). Keeping one
description means the two can never start different graphs.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Dict, List, Optional

BACKENDS = ("mujoco", "urscript")


@dataclass(frozen=True)
class NodeSpec:
    """One process of the graph."""

    package: str
    executable: str
    name: str
    # Parameters given on top of the shared parameter file (they win over it).
    parameters: Dict[str, object] = field(default_factory=dict)
    # Restart it when it dies (the optimiser waits for it and retries the trial).
    respawn: bool = False
    # The campaign is over when this one exits; the others are then stopped.
    main: bool = False
    # False for a plain program (the fake controller): it gets `args`, not `--ros-args`.
    ros_node: bool = True
    args: tuple = ()


def default_params_file() -> str:
    from ament_index_python.packages import get_package_share_directory
    return os.path.join(get_package_share_directory("softbo_bringup"), "config", "sim_campaign.yaml")


def large_frames_env(environ=os.environ) -> Dict[str, str]:
    """Environment the graph's processes need on top of `environ`: Fast DDS's profile with a
    shared-memory segment big enough for camera frames over 512 KB (docs/camera.md), unless
    another RMW is used or a profile file is already set."""
    if environ.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp") != "rmw_fastrtps_cpp":
        return {}
    if environ.get("FASTRTPS_DEFAULT_PROFILES_FILE"):
        return {}
    from ament_index_python.packages import get_package_share_directory
    profile = os.path.join(get_package_share_directory("softbo_camera"), "config",
                           "fastdds_large_frames.xml")
    return {"FASTRTPS_DEFAULT_PROFILES_FILE": profile}


def build_graph(backend: str = "mujoco", run_dir: Optional[str] = None,
                fake_controller: bool = False,
                optimize_parameters: Optional[Dict[str, object]] = None) -> List[NodeSpec]:
    """The nodes of one campaign. backend: 'mujoco' (simulated lab) or 'urscript' (a UR5).

    With 'urscript' the camera reads a real webcam or camera topic as configured in the
    parameter file; fake_controller=True adds the fake UR controller on 127.0.0.1 for a dry
    run without a robot.
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    opt_params: Dict[str, object] = dict(optimize_parameters or {})
    if run_dir is not None:
        opt_params.setdefault("bag_path", os.path.join(run_dir, "bag"))
        opt_params.setdefault("result_file", os.path.join(run_dir, "result.json"))
    nodes = []
    if backend == "urscript" and fake_controller:
        nodes.append(NodeSpec("softbo_ur5_driver", "fake_controller", "fake_controller",
                              respawn=True, ros_node=False))
    nodes += [
        NodeSpec("softbo_ur5_driver", "driver", "driver", {"backend": backend}, respawn=True),
        NodeSpec("softbo_camera", "camera", "camera", respawn=True),
        NodeSpec("softbo_optimizer", "optimize", "optimize", opt_params, main=True),
    ]
    return nodes


def ros_args(spec: NodeSpec, params_file: Optional[str],
             override_file: Optional[str] = None) -> List[str]:
    """The `--ros-args` a node gets: its name, the shared file, then its own overrides.

    rcl lets a node-specific entry of a parameter file win over `-p name:=value` (which
    counts as a `/**` entry) whatever their order, so overrides of a node that the shared
    file also sets must come as a second, node-specific file: `override_file` (written with
    `override_yaml`). Without it they are given as `-p`, fine for keys the file leaves alone.
    """
    if not spec.ros_node:
        return list(spec.args)
    args = list(spec.args) + ["--ros-args", "-r", f"__node:={spec.name}"]
    if params_file:
        args += ["--params-file", params_file]
    if override_file and spec.parameters:
        args += ["--params-file", override_file]
    else:
        for key, value in spec.parameters.items():
            args += ["-p", f"{key}:={format_param(value)}"]
    return args


def override_yaml(spec: NodeSpec) -> str:
    """spec.parameters as a parameter file for that node only (dotted names nested)."""
    import yaml
    params: Dict[str, object] = {}
    for key, value in spec.parameters.items():
        node = params
        parts = key.split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = value
    return yaml.safe_dump({spec.name: {"ros__parameters": params}}, sort_keys=True)


def format_param(value: object) -> str:
    """A parameter value as `-p name:=value` expects it (YAML syntax)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        # Quoted so that a path or word is never read as a number or boolean.
        return "'" + value.replace("'", "''") + "'"
    return repr(value)
