#!/usr/bin/env python3
"""Side-by-side timing of rts and RocketPy on the same rocket, at equal integration accuracy.

Run from the repository root after `cargo build --release --workspace` and
`bash validation/rocketpy/setup.sh`:

    validation/rocketpy/.venv/bin/python validation/rocketpy/timing.py [--repeats N]

The rocket is the matched configuration of compare.py (matched.json for rts; the same
rocket, atmosphere, gravity, rail and drag for RocketPy), flown to apogee by both.

Equal accuracy: each tool flies at the loosest tolerance at which its apogee is within 0.1 m
of its own converged solution.
- rts: matched.json without its h_max (RocketPy's step is unbounded too); the converged
  solution is the flight at relative tolerance 1e-12 (every absolute
  tolerance of matched.json scaled by the same factor); rtol 1e-1 .. 1e-11 are tried (both
  ladders start at 1e-1), and the loosest whose apogee and every tighter one's
  are within 0.1 m is taken.
- RocketPy: rtol 1e-1, 1e-2, ... (its default absolute tolerances scaled by the same
  factor as rtol from its default 1e-6) is tightened until the apogee changes by less than
  0.1 m from one decade to the next; the tighter of those two is its converged solution.

Times:
- rts: the flight in memory in-process (`run::run_in_memory`, from t = 0 to the apogee event,
  loading and wiring excluded and reported apart), through the plugin libraries, median of
  the repetitions, measured by the bench binary (`RTS_BENCH_TIME_MODEL`, host/benches/
  flights.rs); the libraries are loaded once and every flight parsed and wired anew with them
  (`RTS_BENCH_LIBRARIES_ONCE`), as `rts mc` flies its runs and as RocketPy's repetitions
  build the rocket anew with one environment; the same with the libraries loaded again
  before every flight is printed too (their loading, ABI checks included, leaves the caches
  cold for the flight after it: ~9 % slower); output rows every 1 s (the flight model's 1 ms rows are for compare.py's
  maximum-speed fit, not part of the integration). The whole `rts run` process (load, wire,
  fly, write the CSV at 1 ms and the summary) is timed too.
- RocketPy: `Flight(...)` (the integration to apogee; the rocket and environment are built
  before), median of the repetitions.
Both run in this one process run, in --blocks alternating blocks (default 8): a block of
RocketPy's repetitions, then rts's for at least as long a time (so at least as many, and as
many more as fit), and again: this VM's speed changes in spells of tens of milliseconds to
seconds, which two tools timed one after the other sample differently (95x and 332x in two
runs of the earlier layout, RocketPy's repetitions all first). The ratio printed is the
median over the block pairs of the ratio of their medians (the ratio of the medians over all
flights beside it).
"""

import argparse
import atexit
import collections
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, HERE)

import compare  # noqa: E402  (the rocket, environment and rts runner of compare.py)
sys.path.insert(0, os.path.join(ROOT, "host", "benches"))
from side_by_side import bench_executable  # noqa: E402  (locates the flights bench binary)
from rocketpy import Flight  # noqa: E402

MODEL = os.path.join(HERE, "matched.json")
TIMED_MODEL = None  # set in main(): matched.json without h_max
ACCURACY = 0.1  # m of apogee
RTS_REFERENCE_RTOL = 1e-12
RTS_RTOLS = [1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11]
RPY_RTOLS = [1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10]
# RocketPy's default Flight tolerances (rtol 1e-6 with these absolute tolerances)
RPY_DEFAULT_RTOL = 1e-6
RPY_DEFAULT_ATOL = 6 * [1e-3] + 4 * [1e-6] + 3 * [1e-3]


def timed_model():
    """matched.json without its integrator h_max (0.05 s, a bound kept for compare.py's 1 ms
    output grid, not for accuracy): RocketPy's default max_time_step is unbounded too, so both
    tools choose their own steps. Written beside matched.json (same relative paths)."""
    with open(MODEL) as f:
        model = json.load(f, object_pairs_hook=collections.OrderedDict)
    model["integrator"].pop("h_max", None)
    fd, path = tempfile.mkstemp(prefix=".timing_", suffix=".json", dir=HERE)
    with os.fdopen(fd, "w") as f:
        json.dump(model, f, indent=1)
    atexit.register(os.remove, path)
    return path


def rts_flight(exe, rtol, repeats, libraries_once=True):
    """rts's flights through the bench binary: with `libraries_once` the plugin libraries are
    loaded once and every flight parsed and wired anew (as `rts mc` flies its runs), else
    every flight loads them again too."""
    env = dict(os.environ, RTS_BENCH_TIME_MODEL=TIMED_MODEL, RTS_BENCH_RTOL=repr(rtol),
               RTS_BENCH_INTERVAL="1.0", RTS_BENCH_REPEATS=str(repeats))
    if libraries_once:
        env["RTS_BENCH_LIBRARIES_ONCE"] = "1"
    else:
        env.pop("RTS_BENCH_LIBRARIES_ONCE", None)
    res = subprocess.run([exe], cwd=ROOT, env=env, capture_output=True, text=True)
    if res.returncode != 0:
        sys.exit(f"rts bench run failed at rtol {rtol}:\n{res.stderr}")
    d = json.loads(res.stdout.strip().splitlines()[-1])
    body = d["bodies"][0]
    alt = body["extrema"]["out.altitude_m"]
    return {
        "apogee": alt["max"] - alt["min"],
        "time": d["median_s"],
        "load": d["load_and_wire_median_s"],
        "steps": body["stats"]["steps"],
        "evaluations": body["stats"]["evaluations"],
        "times": d["times_s"],
    }


def rts_process(repeats):
    """Wall time of the whole `rts run matched.json` process."""
    times = []
    for _ in range(repeats):
        out = tempfile.mkdtemp(prefix="rts_timing_")
        t0 = time.perf_counter()
        res = subprocess.run([compare.RTS, "run", TIMED_MODEL, "--plugin-dir", compare.PLUGIN_DIR,
                              "-o", out], capture_output=True, text=True)
        times.append(time.perf_counter() - t0)
        if res.returncode != 0:
            sys.exit(f"rts run failed:\n{res.stderr}")
    return statistics.median(times)


def rocketpy_flight(env, rtol, repeats):
    factor = rtol / RPY_DEFAULT_RTOL
    times = []
    apogee = None
    steps = None
    start = time.perf_counter()
    for _ in range(repeats):
        rocket = compare.build_rocket()
        t0 = time.perf_counter()
        flight = Flight(rocket=rocket, environment=env, rail_length=compare.RAIL_LENGTH,
                        inclination=compare.INCLINATION, heading=compare.HEADING,
                        terminate_on_apogee=True, rtol=rtol,
                        atol=[a * factor for a in RPY_DEFAULT_ATOL])
        times.append(time.perf_counter() - t0)
        apogee = float(flight.apogee - env.elevation)
        steps = len(flight.solution)
    return {"apogee": apogee, "time": statistics.median(times), "steps": steps,
            "span": time.perf_counter() - start, "times": times}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="timed RocketPy flights in all")
    ap.add_argument("--blocks", type=int, default=8,
                    help="alternating blocks the RocketPy flights are split into")
    args = ap.parse_args()
    global TIMED_MODEL
    TIMED_MODEL = timed_model()

    exe = bench_executable(ROOT)
    print(f"rts bench binary: {exe}")

    # ------------------------------------------------------------------ rts
    ref = rts_flight(exe, RTS_REFERENCE_RTOL, 1)
    print(f"\nrts, converged (rtol {RTS_REFERENCE_RTOL:g}): apogee {ref['apogee']:.4f} m")
    print(f"{'rtol':>8} {'apogee m':>12} {'diff m':>10} {'steps':>7} {'evals':>7}")
    within = []
    for r in RTS_RTOLS:
        x = rts_flight(exe, r, 1)
        d = x["apogee"] - ref["apogee"]
        print(f"{r:8.0e} {x['apogee']:12.4f} {d:10.4f} {x['steps']:7d} {x['evaluations']:7d}")
        within.append(abs(d) < ACCURACY)
    # the loosest tolerance within 0.1 m whose tighter ones all are too
    rts_rtol = RTS_REFERENCE_RTOL
    for r, ok in reversed(list(zip(RTS_RTOLS, within))):
        if not ok:
            break
        rts_rtol = r

    # ------------------------------------------------------------- RocketPy
    env = compare.rocketpy_matched_environment()
    print("\nRocketPy, tightened until the apogee changes by < 0.1 m per decade of rtol")
    print(f"{'rtol':>8} {'apogee m':>12} {'change m':>10} {'steps':>7}")
    ladder = []
    for r in RPY_RTOLS:
        x = rocketpy_flight(env, r, 1)
        # A flight that never leaves the rail (the solver steps over the thrust rise at the
        # loosest tolerances: apogee 0) is no solution.
        flew = x["apogee"] > 1.0
        change = (x["apogee"] - ladder[-1][1]["apogee"]
                  if ladder and ladder[-1][1]["apogee"] > 1.0 else float("nan"))
        print(f"{r:8.0e} {x['apogee']:12.4f} {change:10.4f} {x['steps']:7d}"
              + ("" if flew else "   (did not leave the rail)"))
        ladder.append((r, x))
        if flew and abs(change) < ACCURACY:
            break
    rpy_ref = ladder[-1][1]["apogee"]
    rpy_rtol = next(r for r, x in ladder
                    if x["apogee"] > 1.0 and abs(x["apogee"] - rpy_ref) < ACCURACY)

    # ------------------------------------------------------ timed, side by side
    # In alternating blocks: a block of RocketPy's flights, then rts's repeated for at least
    # as long, --blocks times. Its flights are ~200 times shorter and this VM's speed changes
    # in spells of tens of milliseconds to seconds: timed one after the other, the two tools
    # may sample different spells (one run gave 95x, the next 332x); each block pair sees
    # the machine within a fraction of a second. The ratio is the median over the pairs of
    # the ratio of their medians; the medians over all flights of each tool are printed too.
    probe = rts_flight(exe, rts_rtol, 5)
    per_block = max(1, math.ceil(args.repeats / args.blocks))
    rpy_times, rts_times, pair_ratios = [], [], []
    reload_times, reload_ratios = [], []
    rpy = rts = reload = None
    span = 0.0
    for _ in range(args.blocks):
        rpy = rocketpy_flight(env, rpy_rtol, per_block)
        span += rpy["span"]
        n = max(per_block, math.ceil(rpy["span"] / (probe["time"] + probe["load"])))
        rts = rts_flight(exe, rts_rtol, n)
        reload = rts_flight(exe, rts_rtol, n, libraries_once=False)
        rpy_times += rpy["times"]
        rts_times += rts["times"]
        reload_times += reload["times"]
        pair_ratios.append(rpy["time"] / rts["time"])
        reload_ratios.append(rpy["time"] / reload["time"])
    rpy_median = statistics.median(rpy_times)
    rts_median = statistics.median(rts_times)
    print(f"\nTimed (medians; {args.blocks} alternating blocks of {per_block} RocketPy flights "
          f"and rts flights for at least as long: {len(rpy_times)} RocketPy flights over "
          f"{span:.1f} s, {len(rts_times)} rts flights):")
    proc = rts_process(args.repeats)
    ratio = statistics.median(pair_ratios)
    print(f"  rts      rtol {rts_rtol:g}: apogee {rts['apogee']:.4f} m "
          f"({rts['apogee'] - ref['apogee']:+.4f} m from converged), {rts['steps']} steps, "
          f"flight {rts_median * 1e3:.3f} ms (libraries loaded once, as `rts mc` flies its "
          f"runs; parse and wire {rts['load'] * 1e3:.1f} ms apart)")
    print(f"  RocketPy rtol {rpy_rtol:g}: apogee {rpy['apogee']:.4f} m "
          f"({rpy['apogee'] - rpy_ref:+.4f} m from converged), {rpy['steps']} solution rows, "
          f"flight {rpy_median * 1e3:.1f} ms")
    print(f"  ratio RocketPy / rts (flight), per block pair: "
          f"{', '.join(f'{r:.0f}x' for r in pair_ratios)}")
    print(f"  ratio RocketPy / rts (flight): {ratio:.0f}x (median of the pairs; "
          f"{rpy_median / rts_median:.0f}x of the medians over all flights)")
    print(f"  rts with the libraries loaded again before every flight (their loading leaves "
          f"the caches cold): flight {statistics.median(reload_times) * 1e3:.3f} ms, ratio "
          f"{statistics.median(reload_ratios):.0f}x (load and wire "
          f"{reload['load'] * 1e3:.1f} ms apart)")
    print(f"  whole `rts run` process (load, wire, fly, CSV at 1 ms, summary): "
          f"{proc * 1e3:.1f} ms; ratio RocketPy flight / rts process: {rpy_median / proc:.1f}x")
    print(f"  converged apogees: rts {ref['apogee']:.4f} m, RocketPy {rpy_ref:.4f} m "
          f"(difference {ref['apogee'] - rpy_ref:+.3f} m: modelling, see README.md)")


if __name__ == "__main__":
    main()
