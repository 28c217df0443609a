"""scripts/benchmark: the same seed writes the same table, byte for byte; bad input fails clearly."""
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / "scripts" / "benchmark"


def run(*args, timeout=300):
    return subprocess.run([str(BENCH), *map(str, args)], capture_output=True, text=True, timeout=timeout)


def test_same_seed_same_table_and_the_outputs_exist(tmp_path):
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    r = run("--experiments", 4, "--methods", "proposed", "ba", "sha", "--seed", 3, "--out", a)
    assert r.returncode == 0, r.stderr
    assert run("--experiments", 4, "--methods", "proposed", "ba", "sha", "--seed", 3, "--out", b,
               "--no-figures").returncode == 0
    assert run("--experiments", 4, "--methods", "proposed", "ba", "sha", "--seed", 4, "--out", c,
               "--no-figures").returncode == 0
    assert (a / "table3.csv").read_bytes() == (b / "table3.csv").read_bytes()
    assert (a / "table3.csv").read_bytes() != (c / "table3.csv").read_bytes()
    lines = (a / "table3.csv").read_text().splitlines()
    assert lines[0].startswith("method,n_inv_mean,n_inv_cv,r_near_gs10,r_clust,true_mean_s,regret_s")
    assert [l.split(",")[0] for l in lines[1:]] == ["proposed", "ba", "sha"]
    for line in lines[1:]:
        f = line.split(",")
        assert 0.0 <= float(f[3]) <= 1.0 and 0.0 <= float(f[4]) <= 1.0 and float(f[6]) >= 0.0
    md = (a / "table3.md").read_text()
    assert "| proposed |" in md and "35.3 (0.21)" in md
    for fig in ("fig9_optimal_values.png", "fig10_optima_on_grid.png", "fig11_investigations.png"):
        assert (a / fig).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "one ask/tell step" in r.stdout and "experiments in" in r.stdout
    assert "proposed" in r.stderr and "4/4" in r.stderr                   # progress display


def test_bad_input_exits_non_zero_with_one_line(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("v,a\n1,2\n")
    r = run("--landscape", bad, "--experiments", 3, "--out", tmp_path / "o")
    assert r.returncode != 0 and "header" in r.stderr and "Traceback" not in r.stderr
    r = run("--methods", "simplex", "--out", tmp_path / "o")
    assert r.returncode != 0 and "unknown method" in r.stderr
    r = run("--landscape", "moon", "--out", tmp_path / "o")
    assert r.returncode != 0 and "moon" in r.stderr and "Traceback" not in r.stderr
