"""DDS Security on the PyPI ROS 2 stack (docs/security.md): what a lab sees if it turns it on."""

import os
import subprocess
import sys

import pytest

from softbo_common.interfaces import ENCLAVES

PROBE = (
    'import rclpy, sys\nfrom rclpy.node import Node\nrclpy.init(args=sys.argv)\n'
    "Node('driver')\nprint('node created')\n"
)
SECURITY_FILES = (
    'identity_ca.cert.pem',
    'cert.pem',
    'key.pem',
    'permissions_ca.cert.pem',
    'governance.p7s',
    'permissions.p7s',
)


def probe_as_driver(env):
    """PROBE (it creates a node) with the driver's enclave, in its own process."""
    return subprocess.run(
        [sys.executable, '-c', PROBE, '--ros-args', '--enclave', ENCLAVES['driver']],
        capture_output=True,
        text=True,
        timeout=60,
        env=env,
    )


@pytest.mark.skipif(
    os.path.isdir('/opt/ros/jazzy'),
    reason='a system ROS 2 may have DDS Security: this checks the PyPI wheels',
)
def test_security_enabled_is_refused_by_the_pypi_fast_dds_with_a_clear_error(tmp_path):
    enclave = tmp_path / 'keystore' / 'enclaves' / ENCLAVES['driver'].strip('/')
    enclave.mkdir(parents=True)
    for name in SECURITY_FILES:  # rcl only checks that they exist before asking Fast DDS
        (enclave / name).write_text('placeholder\n')
    env = {
        **os.environ,
        'ROS_SECURITY_ENABLE': 'true',
        'ROS_SECURITY_STRATEGY': 'Enforce',
        'ROS_SECURITY_KEYSTORE': str(tmp_path / 'keystore'),
    }
    out = probe_as_driver(env)
    assert out.returncode != 0 and 'node created' not in out.stdout
    assert "This Fast DDS version doesn't have the security libraries" in out.stderr, out.stderr


def test_the_enclave_argument_is_harmless_without_security():
    env = {k: v for k, v in os.environ.items() if not k.startswith('ROS_SECURITY')}
    out = probe_as_driver(env)
    assert out.returncode == 0 and 'node created' in out.stdout, out.stderr
