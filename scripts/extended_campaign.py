#!/usr/bin/env python3
"""A whole simulated campaign in the extended motion space (`campaign.sh --space extended`).

    bash scripts/campaign.sh --space extended [--seed S] [--budget N] [--method M] [--out DIR]

Probe, screen, search and replicate (softbo_optimizer.extended.search) on the simulated lab,
each trial through the driver's Sequencer and the camera's settle detection in one process
(sim/extended_lab.py). One line per trial, then the result block with the chosen motion and
its mean t_cy over its replicated trials; result.json and motion.json in the run folder.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def build_parser():
    p = argparse.ArgumentParser(
        prog='campaign.sh --space extended', description=__doc__.split('\n\n')[0]
    )
    p.add_argument('--space', choices=['extended'], default='extended')
    p.add_argument(
        '--seed', type=int, default=0, help='seed of the simulated hands and the optimiser'
    )
    p.add_argument('--budget', type=int, default=60, help='at most this many trials (default 60)')
    p.add_argument(
        '--method', default='proposed', help='optimiser of the (v, a) search (default proposed)'
    )
    p.add_argument(
        '--min-repeats', type=int, default=10, help='trials of the chosen motion (default 10)'
    )
    p.add_argument('--out', default=None, help='run folder (default runs/<date-time>-extended)')
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    os.environ.setdefault('MUJOCO_GL', 'egl')
    from softbo_optimizer.extended.search import ExtendedConfig, ExtendedSearch
    from softbo_ur5_driver.motion.spec import dumps
    from softbo_ur5_driver.sim.extended_lab import SimLab, request_motion

    try:
        config = ExtendedConfig(
            method=args.method, budget=args.budget, min_repeats=args.min_repeats, seed=args.seed
        )
        search = ExtendedSearch(config)
    except ValueError as exc:
        print(f'campaign --space extended: {exc}', file=sys.stderr)
        return 2
    out = args.out or os.path.join(
        ROOT, 'runs', datetime.datetime.now().strftime('%Y%m%d-%H%M%S') + '-extended'
    )
    os.makedirs(out, exist_ok=True)
    t0 = time.monotonic()
    lab = SimLab(args.seed)
    log = open(os.path.join(out, 'trials.jsonl'), 'w', encoding='utf-8')
    try:
        while True:
            req = search.ask()
            if req is None:
                break
            t_cy, ringing, outcome = lab.run(req)
            search.tell(t_cy, ringing)
            motion = request_motion(req)
            note = ''
            if req['stage'] == 'probe':
                note = (
                    f' ringing {ringing.get("frequency_hz") or float("nan"):.3f} Hz, '
                    f'zeta {ringing.get("damping_ratio") or float("nan"):.4f}'
                )
            t_text = f'{t_cy:.3f} s' if t_cy is not None else f'failed ({outcome.message})'
            print(
                f'trial {search.used:2d} [{req["stage"]:6s}] {motion.label()}: t_cy {t_text}{note}',
                flush=True,
            )
            log.write(
                json.dumps(
                    {
                        **req,
                        't_cy_s': t_cy,
                        't_op_s': outcome.t_op_s,
                        't_vib_s': outcome.t_vib_s,
                        'status': outcome.status.name,
                        'ringing': ringing,
                    }
                )
                + '\n'
            )
    finally:
        log.close()
        lab.close()
    result = search.result()
    chosen = None
    if result['best_velocity_mm_s'] is not None:
        chosen = request_motion(
            {
                'velocity_mm_s': result['best_velocity_mm_s'],
                'acceleration_mm_s2': result['best_acceleration_mm_s2'],
                'shapers': result['best_shapers'],
            }
        )
        result['chosen_motion'] = chosen.to_dict()
        with open(os.path.join(out, 'motion.json'), 'w', encoding='utf-8') as f:
            f.write(dumps(chosen))
    result['space'] = 'extended'
    result['wall_s'] = round(time.monotonic() - t0, 1)
    with open(os.path.join(out, 'result.json'), 'w', encoding='utf-8') as f:
        json.dump(result, f, indent=2)
        f.write('\n')
    print('=== softbo campaign (extended space) ===')
    if chosen is not None:
        print(f'chosen motion  : {chosen.label()}')
        print(
            f'mean cycle time: {result["best_mean_t_cy_s"]:.3f} s over {result["best_count"]} trials of it'
        )
    else:
        print('chosen motion  : none (no trial gave a cycle time)')
    sw = result['swing_estimate']
    print(
        'swing estimate : '
        + (
            f'{sw["frequency_hz"]:.3f} Hz, zeta {sw["damping_ratio"]:.4f} (camera, probe)'
            if sw
            else 'none (the probe gave no estimate)'
        )
    )
    print(
        'screen (t_cy)  : '
        + ', '.join(f'{k} {v:.2f} s' for k, v in result['screen_mean_t_cy_s'].items())
    )
    print(f'trials used    : {result["trials"]}')
    print(f'stopped because: {result["stop_reason"]}')
    print(f'wall time      : {result["wall_s"]:.0f} s')
    print(f'result         : {os.path.join(out, "result.json")}')
    print(
        f'check it       : python scripts/sim_repeat.py --motion {os.path.join(out, "result.json")} '
        f'--repeats 20 --seed {args.seed}'
    )
    return 0 if chosen is not None else 1


if __name__ == '__main__':
    sys.exit(main())
