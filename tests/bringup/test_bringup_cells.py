"""`bringup --namespace`: a second complete cell beside the first, on the simulated lab."""

import json
import os

import pytest
from ament_index_python.packages import get_package_prefix

pytestmark = pytest.mark.slow


def _bringup():
    return os.path.join(get_package_prefix('softbo_bringup'), 'lib', 'softbo_bringup', 'bringup')


def _run_dir(runs):
    (only,) = os.listdir(runs)
    return os.path.join(runs, only)


def test_two_cells_at_once_each_with_its_own_bag_and_the_shared_files_values(tmp_path, spawn):
    from softbo_optimizer.bag.reader import BagReader

    cell1 = spawn(
        [_bringup(), '--max-trials', '2', '--no-report', '--runs', tmp_path / 'runs1'], name='cell1'
    )
    cell2 = spawn(
        [
            _bringup(),
            '--namespace',
            '/cell2',
            '--max-trials',
            '3',
            '--no-report',
            '--runs',
            tmp_path / 'runs2',
            '--set',
            'camera:debounce_frames=3',
        ],
        name='cell2',
    )
    for cell, n, runs, ns in (
        (cell1, 2, tmp_path / 'runs1', ''),
        (cell2, 3, tmp_path / 'runs2', '/cell2'),
    ):
        assert cell.wait(timeout_s=240) == 0, cell.output()[-3000:]
        run = _run_dir(runs)
        assert run.endswith('-cell2') == bool(ns)
        assert json.load(open(os.path.join(run, 'result.json')))['trials'] == n
        reader = BagReader(os.path.join(run, 'bag'))
        topics = set(reader.topics())
        assert topics and all(t.startswith('/cell2/') == bool(ns) for t in topics), topics
        records = [m for m, _ in reader.decoded() if m.topic.endswith('softbo/trials')]
        assert len(records) == n
        camera_log = open(os.path.join(run, 'logs', 'camera.log')).read()
        # The shared file's E_th holds under the namespace; --set beats the file's K = 2.
        assert 'E_th = 28.4' in camera_log, camera_log[:2000]
        assert ('K = 3' if ns else 'K = 2') in camera_log, camera_log[:2000]


def test_bringup_refuses_a_node_section_a_namespace_would_drop(tmp_path, spawn):
    old = tmp_path / 'old.yaml'
    old.write_text('camera:\n  ros__parameters:\n    energy_threshold: 28.4\n')
    run = spawn([_bringup(), '--params', old, '--namespace', 'cell2', '--runs', tmp_path / 'runs'])
    assert run.wait(timeout_s=60) == 2
    assert "section 'camera' does not apply to /cell2/camera" in run.output()
    assert not os.path.exists(tmp_path / 'runs')
