"""The `optimize` node: a live campaign through the driver's RunTrial service, into a bag.

    ros2 run softbo_optimizer optimize --ros-args --params-file config/optimize.yaml
    ros2 run softbo_optimizer optimize --ros-args -p method:=ba -p max_trials:=20
    ros2 run softbo_optimizer optimize --ros-args -p resume_bag:=runs/<ts>/campaign

A thin adapter: the loop is campaign.Campaign, and the node only wires ROS to it:
parameters (declared parameters, live changes), trial_client (RunTrial calls),
recorder (the bag, softbo/trials and softbo/latest_trial), console (what people read),
campaign_session (start to end), node_runtime (signals, executor).

SIGINT (Ctrl-C) and SIGTERM stop the campaign after the trial in progress, which is finished
and recorded; a second signal abandons the trial in progress (it is not recorded; resume
repeats the decision). Exit codes: 0 finished or stopped on request, 2 bad parameters, bag or
output path, 3 driver not available, 1 anything else.
"""

import sys

import rclpy
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from softbo_common import node_uniqueness
from softbo_common.interfaces import OPTIMIZE_NODE
from softbo_common.teardown import end_process

from .console import Reporter
from .parameters import NodeParameters
from .recorder import Recorder
from .runtime import Spinner, StopFlags, install_signal_handlers
from .session import EXIT_CONFIG, EXIT_FAILURE, EXIT_OK, run_campaign
from .trial_client import TrialClient


class OptimizeNode(Node):
    def __init__(self, reporter: Reporter = None, **kwargs):
        # Every override is declared first, so that the node sees exactly what rcl merged
        # (parameters.py re-declares its own with descriptors and names the unknown).
        super().__init__(
            OPTIMIZE_NODE, automatically_declare_parameters_from_overrides=True, **kwargs
        )
        self.reporter = reporter or Reporter()
        self.flags = StopFlags()
        self.parameters = NodeParameters(self)
        group = ReentrantCallbackGroup()
        self.recorder = Recorder(self, group)
        self.trials = TrialClient(
            self,
            group,
            self.parameters.live,
            self.flags.stop_requested,
            self.flags.abort_requested,
            home_seen_s=self.recorder.home_seen_s,
        )
        self.uniqueness = node_uniqueness.watch(self, 'optimize')


def main(args=None):
    if args is None:
        args = sys.argv
    reporter = Reporter()
    if any(a in ('-h', '--help') for a in args[1:]) and '--ros-args' not in args:
        reporter.say(__doc__.strip().replace('\n    ', '\n  '))
        reporter.say(
            '\nusage: optimize [--ros-args -p NAME:=VALUE ... | --params-file FILE]\n'
            'parameters: see config/optimize.yaml and docs/campaigns.md'
        )
        return EXIT_OK
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        node = OptimizeNode(reporter)
    except Exception as error:  # bad --ros-args or params file: say so, no traceback
        reporter.error(f'bad arguments or parameters: {error}')
        return end_process(None, EXIT_CONFIG, name='optimize')
    install_signal_handlers(node.flags, reporter)
    spinner = Spinner(node)
    code = EXIT_FAILURE  # what the teardown exits with if the campaign does not return
    try:
        code = run_campaign(node)
    except Exception as error:  # last resort: say what happened, keep the bag closed
        reporter.error(f'failed: {type(error).__name__}: {error}')
        node.recorder.close()
    finally:
        spinner.shutdown()
        end_process(node, code, name='optimize')
    return code


if __name__ == '__main__':
    sys.exit(main())
