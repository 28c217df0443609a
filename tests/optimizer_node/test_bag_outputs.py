"""Outputs a person must be able to trust: garbage metadata.yaml, empty files, unwritable
result files and full disks give one clear line and leave nothing behind that blocks a rerun
or a resume. The full-disk tests run optimize on a real, small tmpfs (in a private mount
namespace, `unshare -rm`)."""

import json
import os
import shutil
import subprocess

import pytest
from node_commands import SMALL_DOMAIN, progress
from test_report import _bag

from softbo_optimizer.bag import BagReader
from softbo_optimizer.campaign.bag_contents import CampaignBagError, read_campaign_bag
from softbo_optimizer.campaign.result_file import check_writable
from softbo_optimizer.tools import replay, report


@pytest.mark.parametrize(
    'content, says',
    [
        (b'rosbag2_bagfile_information:\n  version: 9\n  \xff\xfe bad\n', 'not UTF-8 text'),
        (b'- just\n- a list\n', 'found a YAML list'),
        (b'"a string"\n', 'found a YAML str'),
        (b'', 'found an empty file'),
        (b'rosbag2_bagfile_information: [1, 2]\n', 'rosbag2_bagfile_information mapping'),
        (b'key: [unclosed\n', 'not valid YAML'),
    ],
)
def test_garbage_metadata_is_one_clear_error_in_replay_report_and_resume(
    tmp_path, capsys, content, says
):
    bag = str(tmp_path / 'bag')
    _bag(bag, 'proposed', trials=2)
    with open(os.path.join(bag, 'metadata.yaml'), 'wb') as f:
        f.write(content)
    with pytest.raises(CampaignBagError) as error:
        read_campaign_bag(bag)  # what resume reads
    assert says in str(error.value) and 'metadata.yaml' in str(error.value)
    capsys.readouterr()
    assert report.main([bag]) == 2
    assert replay.offline_check(bag) == 2
    assert replay.main([bag]) == 2
    err = capsys.readouterr().err
    assert err.count(says) == 3 and 'Traceback' not in err and len(err.splitlines()) == 3


def test_a_bag_of_only_an_empty_file_says_so(tmp_path):
    bag = tmp_path / 'campaign'
    bag.mkdir()
    (bag / 'campaign_0.mcap').write_bytes(b'')
    with pytest.raises(CampaignBagError) as error:
        read_campaign_bag(str(bag))
    text = str(error.value)
    assert 'campaign_0.mcap is empty' in text and 'no trial was recorded' in text
    assert 'not a softbo campaign' not in text


def test_result_file_and_bag_writability_are_checked_without_writing(tmp_path):
    assert check_writable(str(tmp_path / 'r.json')) == ''
    assert check_writable(str(tmp_path / 'new' / 'deeper' / 'r.json')) == ''
    assert not os.path.exists(tmp_path / 'new') and not os.path.exists(tmp_path / 'r.json.tmp')
    assert 'is a directory' in check_writable(str(tmp_path))
    (tmp_path / 'file').write_text('x')
    assert 'cannot create the folder' in check_writable(str(tmp_path / 'file' / 'r.json'))


def _unshare_available():
    if not shutil.which('unshare'):
        return False
    probe = subprocess.run(
        [
            'unshare',
            '-rm',
            'sh',
            '-c',
            'd=$(mktemp -d) && mount -t tmpfs -o size=16k tmpfs $d && umount $d && rmdir $d',
        ],
        capture_output=True,
    )
    return probe.returncode == 0


needs_small_disk = pytest.mark.skipif(
    not _unshare_available(),
    reason='needs `unshare -rm` and tmpfs mounts (user namespaces) for a real small disk',
)


def _on_small_disk(tmp_path, size_kb, script, env=None):
    """Run a shell script with $D a fresh tmpfs of size_kb (private to the script)."""
    disk = tmp_path / 'disk'
    disk.mkdir(exist_ok=True)
    full = f'mount -t tmpfs -o size={size_kb}k tmpfs {disk} && D={disk} && ' + script
    return subprocess.run(
        ['unshare', '-rm', 'bash', '-c', full],
        capture_output=True,
        text=True,
        timeout=240,
        env=env or os.environ.copy(),
    )


@needs_small_disk
def test_a_new_bag_on_a_full_disk_leaves_nothing_behind(tmp_path):
    # 4 kB (one page): the directory and the first file fit, its metadata.yaml does not
    code = (
        'import sys\nfrom softbo_optimizer.bag import BagWriter, BagWriteError\n'
        'try:\n    BagWriter(sys.argv[1])\nexcept BagWriteError as e:\n'
        '    print("REFUSED", e)\n'
    )
    proc = _on_small_disk(
        tmp_path,
        4,
        f"python -c '{code}' $D/campaign; ls -A $D; echo LISTED",
    )
    assert 'REFUSED' in proc.stdout and 'No space left on device' in proc.stdout, proc
    assert 'campaign_0.mcap' in proc.stdout  # named in the message ...
    listing = proc.stdout.split('REFUSED')[1].split('\n', 1)[1]
    assert listing.strip() == 'LISTED'  # ... and not left behind


@pytest.mark.slow
@needs_small_disk
def test_a_full_disk_mid_campaign_names_the_file_and_the_bag_resumes(
    tmp_path, spawn, trial_server, optimize_exe
):
    trial_server('--delay-s', '0.05')
    out = tmp_path / 'saved'
    script = (
        f'{optimize_exe} --ros-args -p bag_path:=$D/campaign -p max_trials:=40 '
        f'-p seed:=4 -p result_file:={tmp_path}/result.json {" ".join(SMALL_DOMAIN)}; '
        f'echo EXIT=$?; cp -a $D/campaign {out}'
    )
    proc = _on_small_disk(tmp_path, 60, script)
    text = proc.stdout + proc.stderr
    assert 'EXIT=1' in text, text
    printed = progress(text)
    assert 2 <= len(printed) < 40, text
    assert (
        f'cannot write trial n={len(printed) + 1} to {tmp_path}/disk/campaign/'
        'campaign_0.mcap: No space left on device'
    ) in text, text
    assert (
        f'resume the campaign with: ros2 run softbo_optimizer optimize --ros-args '
        f'-p resume_bag:={tmp_path}/disk/campaign' in text
    )
    assert 'Traceback' not in text
    # every printed trial is in the bag, and the bag resumes (on a disk with room)
    # (the failed trial's own record may have reached the disk before its flush failed)
    recorded = [m.n for _msg, m in BagReader(str(out)).decoded(['/softbo/trials'])]
    assert recorded[: len(printed)] == [p['n'] for p in printed]
    assert len(recorded) in (len(printed), len(printed) + 1)
    resumed = spawn(
        [
            optimize_exe,
            '--ros-args',
            '-p',
            f'resume_bag:={out}',
            '-p',
            f'max_trials:={len(recorded) + 2}',
            '-p',
            'seed:=4',
            *SMALL_DOMAIN,
        ],
        name='resumed',
    )
    assert resumed.wait(90) == 0, resumed.output()
    assert [p['n'] for p in progress(resumed.output())] == [len(recorded) + 1, len(recorded) + 2]
    assert json.load(open(f'{out}_result.json'))['trials'] == len(recorded) + 2


@pytest.mark.slow
@needs_small_disk
def test_unwritable_result_file_or_bag_path_is_refused_before_the_driver_is_asked(
    tmp_path, spawn, trial_server, optimize_exe
):
    server = trial_server()
    bag = tmp_path / 'campaign'
    script = (
        f'mount -o remount,ro $D && '
        f'{optimize_exe} --ros-args -p bag_path:={bag} -p result_file:=$D/result.json; '
        f'echo EXIT=$?; {optimize_exe} --ros-args -p bag_path:=$D/campaign; echo EXIT=$?'
    )
    proc = _on_small_disk(tmp_path, 64, script)
    text = proc.stdout + proc.stderr
    assert text.count('EXIT=2') == 2, text
    assert (
        f'optimize: cannot write the result file {tmp_path}/disk/result.json: Read-only file system'
    ) in text
    assert f'optimize: cannot create the bag directory {tmp_path}/disk/campaign' in text
    assert not bag.exists() and 'Traceback' not in text
    assert '"trial_id"' not in server.output()  # no RunTrial was sent
