#!/usr/bin/env python3
"""Compares two builds of the `waymaker` tool on every benchmark command.

Each command runs old, new, new, old (so that a drift of the machine's load
falls on both sides), with one libtorch thread. The answers (every JSON
field that is not a timing) must be identical; the speeds are printed as the
ratio new / old of the two runs' means. Prints one JSON object.

    scripts/compare-bench.py OLD_BINARY NEW_BINARY [BENCH_DIR]

BENCH_DIR defaults to ../shared/bench (the benchmark scenes and paths).
Exits 1 when an answer differs.
"""
import json
import os
import subprocess
import sys

# Fields whose names contain one of these are timings or derived from them;
# every other field (counts, lengths, trajectory durations, settings) is an
# answer.
TIMING = (
    "per_s", "ns_per", "_ns", "compute_", "solve_time", "simplify_time", "build_s",
    "cpu_s", "realtime", "speedup", "to_reference", "gflops",
)


def commands(bench):
    return {
        "validity arm4-obs4": ["bench", "validity", "--scene", f"{bench}/arm4-obs4.json"],
        "plan arm4-obs4 rrt_connect": [
            "bench", "plan", "--scene", f"{bench}/arm4-obs4.json", "--planner", "rrt_connect"],
        "plan arm7-obs8 prm": [
            "bench", "plan", "--scene", f"{bench}/arm7-obs8.json", "--planner", "prm"],
        "topp": ["bench", "topp", "--paths", f"{bench}/topp_paths.json"],
        "sim pusher-4obs": ["bench", "sim", "--task", "pusher-4obs", "--steps", "5000"],
        "sac 256x256": [
            "bench", "sac", "--threads", "1", "--repeats", "3", "--no-reference",
            "--hidden", "256,256"],
    }


def is_timing(key):
    return any(t in key for t in TIMING)


def answers(value):
    """The report without its timings."""
    if isinstance(value, dict):
        return {k: answers(v) for k, v in value.items() if not is_timing(k)}
    if isinstance(value, list):
        return [answers(v) for v in value]
    return value


def timings(value, prefix=""):
    """The report's top-level and per-item timings, flattened."""
    out = {}
    if isinstance(value, dict):
        for k, v in value.items():
            out.update(timings(v, f"{prefix}.{k}" if prefix else k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            out.update(timings(v, f"{prefix}[{i}]"))
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        if is_timing(prefix.rsplit(".", 1)[-1]):
            out[prefix] = value
    return out


def run(binary, args):
    env = dict(os.environ, OMP_NUM_THREADS="1")
    done = subprocess.run([binary] + args, capture_output=True, text=True, env=env)
    if done.returncode != 0:
        sys.exit(f"{binary} {' '.join(args)} failed:\n{done.stderr}")
    return json.loads(done.stdout)


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    old, new = sys.argv[1], sys.argv[2]
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    bench = sys.argv[3] if len(sys.argv) == 4 else os.path.join(root, "..", "shared", "bench")
    report, same_everywhere = {}, True
    for name, args in commands(bench).items():
        a1, b1, b2, a2 = run(old, args), run(new, args), run(new, args), run(old, args)
        same = answers(a1) == answers(a2) == answers(b1) == answers(b2)
        same_everywhere &= same
        t_old = [timings(a1), timings(a2)]
        t_new = [timings(b1), timings(b2)]
        ratios = {
            k: (t_new[0][k] + t_new[1][k]) / (t_old[0][k] + t_old[1][k])
            for k in t_old[0]
            if k in t_new[0] and t_old[0][k] + t_old[1][k] > 0
        }
        report[name] = {"answers_identical": same, "new_over_old": ratios}
    print(json.dumps({"old": old, "new": new, "commands": report}, indent=1))
    sys.exit(0 if same_everywhere else 1)


if __name__ == "__main__":
    main()
