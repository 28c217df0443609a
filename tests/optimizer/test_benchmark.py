"""scripts/benchmark: the same seed writes the same table, byte for byte; bad input fails clearly."""

import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / 'scripts' / 'benchmark'


def run(*args, timeout=300):
    return subprocess.run(
        [str(BENCH), *map(str, args)], capture_output=True, text=True, timeout=timeout
    )


def test_same_seed_same_table_and_the_outputs_exist(tmp_path):
    a, b, c = tmp_path / 'a', tmp_path / 'b', tmp_path / 'c'
    small = ['--experiments', 4, '--methods', 'proposed', 'ba', 'sha']
    r = run(*small, '--seed', 3, '--out', a)
    assert r.returncode == 0, r.stderr
    assert run(*small, '--seed', 3, '--out', b, '--no-figures').returncode == 0
    assert run(*small, '--seed', 4, '--out', c, '--no-figures').returncode == 0
    assert (a / 'table3.csv').read_bytes() == (b / 'table3.csv').read_bytes()
    assert (a / 'table3.csv').read_bytes() != (c / 'table3.csv').read_bytes()
    lines = (a / 'table3.csv').read_text().splitlines()
    assert lines[0].startswith(
        'method,n_inv_mean,n_inv_cv,r_near_gs10,r_clust,true_mean_s,regret_s'
    )
    assert [line.split(',')[0] for line in lines[1:]] == ['proposed', 'ba', 'sha']
    for line in lines[1:]:
        f = line.split(',')
        assert 0.0 <= float(f[3]) <= 1.0 and 0.0 <= float(f[4]) <= 1.0 and float(f[6]) >= 0.0
    md = (a / 'table3.md').read_text()
    assert '| proposed |' in md and '35.3 (0.21)' in md
    for fig in ('fig9_optimal_values.png', 'fig10_optima_on_grid.png', 'fig11_investigations.png'):
        assert (a / fig).read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert 'one ask/tell step' in r.stdout and 'experiments in' in r.stdout
    assert 'proposed' in r.stderr and '4/4' in r.stderr  # progress display


def test_bad_input_exits_non_zero_with_one_line(tmp_path):
    bad = tmp_path / 'bad.csv'
    bad.write_text('v,a\n1,2\n')
    r = run('--landscape', bad, '--experiments', 3, '--out', tmp_path / 'o')
    assert r.returncode != 0 and 'header' in r.stderr and 'Traceback' not in r.stderr
    r = run('--methods', 'simplex', '--out', tmp_path / 'o')
    assert r.returncode != 0 and 'unknown method' in r.stderr
    r = run('--landscape', 'moon', '--out', tmp_path / 'o')
    assert r.returncode != 0 and 'moon' in r.stderr and 'Traceback' not in r.stderr


def test_new_columns_anytime_table_and_trials_to_match_for_any_landscape(tmp_path):
    from softbo_optimizer.benchmark.landscape_gen import generate

    csv_path = tmp_path / 'gen.csv'
    generate('narrow_valley', 3).to_csv(csv_path)
    out = tmp_path / 'o'
    r = run(
        '--landscape',
        csv_path,
        '--experiments',
        3,
        '--methods',
        'proposed,nbo,ba',
        '--budgets',
        '5,10',
        '--out',
        out,
        '--no-figures',
    )
    assert r.returncode == 0, r.stderr
    lines = (out / 'table3.csv').read_text().splitlines()
    head = lines[0].split(',')
    assert head[:11] == [
        'method',
        'n_inv_mean',
        'n_inv_cv',
        'r_near_gs10',
        'r_clust',
        'true_mean_s',
        'regret_s',
        'reported_mean_s',
        'reported_std_s',
        'experiments',
        'top4',
    ]
    assert head[11:] == ['regret_p90_s', 'p_true_best']
    assert [line.split(',')[0] for line in lines[1:]] == ['proposed', 'ba', 'nbo']
    for line in lines[1:]:
        f = line.split(',')
        assert float(f[11]) >= 0.0 and 0.0 <= float(f[12]) <= 1.0
    anytime = (out / 'anytime.csv').read_text().splitlines()
    assert anytime[0] == 'method,regret_at_5_s,regret_at_10_s,p90_at_5_s,p90_at_10_s'
    assert {line.split(',')[0] for line in anytime[1:]} == {'proposed', 'nbo', 'ba'}
    assert '| B = 5 | B = 10 |' in r.stdout and 'Trials to match' in r.stdout
    assert 'one ask/tell step of nbo' in r.stdout and 'nbo, 100 experiments' in r.stdout
    assert 'P(true best)' in (out / 'table3.md').read_text()


def test_unknown_method_in_a_comma_list_is_one_clear_error(tmp_path):
    r = run('--methods', 'proposed,nope', '--out', tmp_path / 'o')
    assert r.returncode != 0 and "unknown method(s) ['nope']" in r.stderr
