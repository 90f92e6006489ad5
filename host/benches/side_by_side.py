#!/usr/bin/env python3
"""Side-by-side timing of this checkout against another revision, on this noisy machine.

    python3 host/benches/side_by_side.py --base REV [--rounds N] [--case vsb30] [--flight FILE]
        [--instructions | --evaluations]

Builds REV (release, workspace and the flights bench) in a git worktree under
target/side-by-side/, builds this checkout, then alternates the two bench binaries for N
rounds (default 8) so that both sides see the same machine states:
- for each --case word (default: vsb30 and case06): the bench's single-evaluation figures
  (full, derivative and trial-stage evaluation, dynamic and static, ns; a base without the
  trial-stage figure is compared on its derivative evaluation) and the in-memory flight (ms);
- for each --flight model (default: each revision's own validation/rocketpy/matched.json
  without its h_max, rows every 1 s, at --rtol (default 1e-2, where validation/rocketpy/
  timing.py times it since round 8)): its in-memory flight (us, RTS_BENCH_TIME_MODEL).
Prints per side the minimum and the median over the rounds of each figure (each round's
figure is itself the bench's median), and the ratio this / base. Noise only ever adds time,
so the minima are the steadiest comparison; the medians show the spread.

With --instructions, instead of timing: each side's bench run once under valgrind's
callgrind, the instructions executed per full, derivative and trial-stage evaluation of each
case (RTS_BENCH_PROFILE_EVAL on its flight model) and per in-memory flight of each --flight
model, and the ratio. Deterministic (the same binaries give the same counts), so it separates
a change's effect on the work from this machine's noise; instructions are not time (a chain
of divisions and square roots costs latency, not instructions), so it complements the timing.

With --evaluations, only the single-evaluation figures of each case, from the bench's
RTS_BENCH_PROFILE_EVAL mode (one evaluation loop, about a second per run instead of the
whole bench's tens of seconds), the sides alternating in both orders over the rounds (default
20 here): this machine's speed changes in spells of seconds to minutes, which a whole bench
run of one side often spans alone. Prints the minima and the median of the rounds' ratios.

Standard library only; needs git and cargo (and valgrind for --instructions).
"""

import argparse
import collections
import glob
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def run(cmd, cwd, env=None, capture=True):
    res = subprocess.run(cmd, cwd=cwd, env=env, capture_output=capture, text=True)
    if res.returncode != 0:
        sys.exit(f"{' '.join(cmd)} (in {cwd}) failed:\n{res.stderr if capture else ''}")
    return res.stdout


def bench_executable(tree):
    """Build (if needed) and locate the bench binary of host/benches/flights.rs in `tree`."""
    out = run(["cargo", "bench", "-p", "rts-host", "--bench", "flights", "--no-run",
               "--message-format=json"], tree)
    for line in out.splitlines():
        try:
            msg = json.loads(line)
        except json.JSONDecodeError:
            continue
        if msg.get("reason") == "compiler-artifact" and msg.get("executable") \
                and msg["target"]["name"] == "flights":
            return msg["executable"]
    sys.exit(f"no bench executable `flights` in {tree}")


def bench_binary(tree):
    """Build the workspace (the plugin libraries) and the flights bench of `tree`; the bench
    executable's path."""
    run(["cargo", "build", "--release", "--workspace"], tree, capture=False)
    return bench_executable(tree)


def worktree(rev):
    """A worktree of `rev` under target/side-by-side/ (made or moved there)."""
    sha = run(["git", "rev-parse", "--verify", rev + "^{commit}"], ROOT).strip()
    path = os.path.join(ROOT, "target", "side-by-side", sha[:12])
    if not os.path.isdir(path):
        run(["git", "worktree", "add", "--detach", path, sha], ROOT)
    return path, sha[:12]


def table_row(lines, title):
    """The first data row after the line starting with `title`, the `± x%` spreads removed."""
    start = next(k for k, line in enumerate(lines) if line.startswith(title))
    for line in lines[start + 1:]:
        fields = re.sub(r"±\s*[0-9.]+%", "", line).split()
        if fields and fields[0] != "case" and not fields[0].startswith("("):
            return fields
    sys.exit(f"no row after {title!r}")


def case_figures(binary, cwd, case):
    out = run([binary, case], cwd, env=dict(os.environ, RTS_BENCH_REPEATS="1"))
    lines = out.splitlines()
    flight = table_row(lines, "Flight (run into")
    derivative = table_row(lines, "One derivative evaluation")
    memory = table_row(lines, "Flight in memory")
    return {
        f"{case} full evaluation, dynamic (ns)": float(flight[5]),
        f"{case} full evaluation, static (ns)": float(flight[6]),
        f"{case} derivative evaluation, dynamic (ns)": float(derivative[1]),
        f"{case} derivative evaluation, static (ns)": float(derivative[2]),
        # the trial-stage figures (columns 6 and 7) from the revision that added them on
        **({f"{case} trial-stage evaluation, dynamic (ns)": float(derivative[5]),
            f"{case} trial-stage evaluation, static (ns)": float(derivative[6])}
           if len(derivative) > 6 else {}),
        f"{case} flight in memory (ms)": float(memory[1]),
    }


def flight_figure(binary, cwd, model, rtol, interval):
    env = dict(os.environ, RTS_BENCH_TIME_MODEL=model, RTS_BENCH_REPEATS="51")
    if rtol:
        env["RTS_BENCH_RTOL"] = rtol
    if interval:
        env["RTS_BENCH_INTERVAL"] = interval
    out = run([binary], cwd, env=env)
    data = json.loads(out.strip().splitlines()[-1])
    return {f"{os.path.basename(model)} in memory (us)": 1e6 * data["median_s"]}


def timed_rocketpy_model(tree):
    """`tree`'s own matched.json (each side flies its revision's settings) without h_max,
    written beside it (its data files resolve there)."""
    here = os.path.join(tree, "validation", "rocketpy")
    with open(os.path.join(here, "matched.json")) as f:
        model = json.load(f)

    def strip(o):
        if isinstance(o, dict):
            o.pop("h_max", None)
            for v in o.values():
                strip(v)
        elif isinstance(o, list):
            for v in o:
                strip(v)

    strip(model)
    path = os.path.join(here, ".side_by_side_matched.json")
    with open(path, "w") as f:
        json.dump(model, f)
    return path


def callgrind_inclusive(path, names):
    """Inclusive instructions per call of each function named in `names` (exact symbol names),
    summed over its call sites in the callgrind output `path`: {name: (calls, Ir per call)}."""
    ids, calls, cost = {}, collections.Counter(), collections.Counter()
    callee, pending = None, None
    with open(path) as f:
        for line in f:
            m = re.match(r"(c?fn)=\((\d+)\)(?: (.*))?$", line.rstrip("\n"))
            if m:
                kind, idx, name = m.groups()
                if name:
                    ids[idx] = name
                callee = idx if kind == "cfn" else None
                continue
            m = re.match(r"calls=(\d+)", line)
            if m and callee is not None:
                pending = (callee, int(m.group(1)))
                continue
            if pending and re.match(r"^[+-]?(0x)?[0-9a-f]+ \d+", line) or \
                    pending and line.startswith("* "):
                idx, n = pending
                calls[idx] += n
                cost[idx] += int(line.split()[1])
                pending = None
    out = {}
    for idx, name in ids.items():
        if name in names and calls[idx]:
            out[name] = (calls[idx], cost[idx] / calls[idx])
    return out


def case_model(tree, case):
    """The flight model of bench case word `case` in `tree` (flight-models/**/<case>*.json: the
    exact stem, else the shortest stem starting with it)."""
    found = sorted(glob.glob(os.path.join(tree, "flight-models", "**", case + "*.json"),
                             recursive=True), key=lambda p: len(os.path.basename(p)))
    if not found:
        sys.exit(f"no flight model for case {case!r} under {tree}/flight-models")
    return found[0]


EVALUATIONS = {
    "full": "rts_host::engine::Evaluator::evaluate",
    "derivative": "rts_host::engine::Evaluator::evaluate_derivatives",
    "trial-stage": "rts_host::engine::Evaluator::evaluate_trial",
}
FLIGHT = "rts_host::run::run_in_memory_deferred"


def instruction_figures(binary, tree, cases, flights, rtol, interval):
    """{figure: instructions} of one side, from one run of the bench under callgrind per case
    and per flight model."""
    got = {}
    scratch = tempfile.mkdtemp(prefix="rts-callgrind-")
    try:
        for case in cases:
            out = os.path.join(scratch, f"{case}.out")
            env = dict(os.environ, RTS_BENCH_REPEATS="1",
                       RTS_BENCH_PROFILE_EVAL=case_model(tree, case))
            run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", binary], tree,
                env=env)
            per_call = callgrind_inclusive(out, set(EVALUATIONS.values()))
            for what, name in EVALUATIONS.items():
                if name in per_call:
                    got[f"{case} {what} evaluation (instructions)"] = per_call[name][1]
        for model in flights:
            out = os.path.join(scratch, "flight.out")
            env = dict(os.environ, RTS_BENCH_TIME_MODEL=model, RTS_BENCH_REPEATS="2",
                       RTS_BENCH_LIBRARIES_ONCE="1")
            if rtol:
                env["RTS_BENCH_RTOL"] = rtol
            if interval:
                env["RTS_BENCH_INTERVAL"] = interval
            run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", binary], tree,
                env=env)
            per_call = callgrind_inclusive(out, {FLIGHT})
            if FLIGHT in per_call:
                got[f"{os.path.basename(model)} flight (instructions)"] = per_call[FLIGHT][1]
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return got


def evaluation_figures(binary, tree, case):
    """{figure: ns} of one RTS_BENCH_PROFILE_EVAL run of the bench on case word `case`: the
    fastest of its three samples of each evaluation (a base whose bench does not print the
    trial-stage figure gives the other two)."""
    env = dict(os.environ, RTS_BENCH_REPEATS="3", RTS_BENCH_PROFILE_EVAL=case_model(tree, case))
    out = run([binary], tree, env=env)
    got = collections.defaultdict(list)
    pattern = (r": ([\d.]+) ns per evaluation .*?, ([\d.]+) ns per derivative evaluation"
               r"(?: .*?, ([\d.]+) ns per trial-stage evaluation)?")
    for line in out.splitlines():
        m = re.search(pattern, line)
        if not m:
            continue
        for what, v in zip(("full", "derivative", "trial-stage"), m.groups()):
            if v is not None:
                got[f"{case} {what} evaluation, dynamic (ns)"].append(float(v))
    if not got:
        sys.exit(f"no evaluation figures from {binary} for case {case!r}")
    return {k: min(v) for k, v in got.items()}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--base", required=True, help="git revision to compare against")
    ap.add_argument("--rounds", type=int,
                    help="alternating rounds (default 8; 20 with --evaluations)")
    ap.add_argument("--case", action="append", help="bench case filter (repeatable)")
    ap.add_argument("--flight", action="append", help="flight model for RTS_BENCH_TIME_MODEL")
    ap.add_argument("--rtol", default="1e-2", help="rtol of the --flight models (timing.py's choice)")
    ap.add_argument("--interval", default="1.0", help="row interval of the --flight models, s")
    ap.add_argument("--instructions", action="store_true",
                    help="count instructions under callgrind instead of timing")
    ap.add_argument("--evaluations", action="store_true",
                    help="time only the single evaluations, in short alternating runs")
    args = ap.parse_args()
    if args.instructions and shutil.which("valgrind") is None:
        sys.exit("--instructions needs valgrind (apt-get install valgrind)")
    cases = args.case or ["vsb30", "case06"]
    base_tree, base_sha = worktree(args.base)
    sides = {"base": (bench_binary(base_tree), base_tree), "this": (bench_binary(ROOT), ROOT)}
    flights = {side: [os.path.abspath(f) for f in args.flight] if args.flight else
               [timed_rocketpy_model(tree)] for side, (_, tree) in sides.items()}
    if args.instructions:
        counts = {side: instruction_figures(binary, tree, cases, flights[side], args.rtol,
                                            args.interval)
                  for side, (binary, tree) in sides.items()}
        print(f"base {args.base} ({base_sha}) vs this checkout: instructions per call "
              f"(callgrind, deterministic)")
        print(f"{'figure':52} {'base':>12} {'this':>12} {'ratio':>6}")
        for k, t in counts["this"].items():
            b = counts["base"].get(k)
            if b:
                print(f"{k:52} {b:12.0f} {t:12.0f} {t / b:6.3f}")
        return
    if args.evaluations:
        rounds = args.rounds or 20
        figures = {"base": {}, "this": {}}
        for r in range(rounds):
            order = list(sides.items()) if r % 2 == 0 else list(reversed(sides.items()))
            for side, (binary, tree) in order:
                for case in cases:
                    for k, v in evaluation_figures(binary, tree, case).items():
                        figures[side].setdefault(k, []).append(v)
        print(f"base {args.base} ({base_sha}) vs this checkout, {rounds} alternating rounds "
              f"of single evaluations (RTS_BENCH_PROFILE_EVAL)")
        print(f"{'figure':52} {'base min':>10} {'this min':>10} {'ratio':>6} "
              f"{'ratio of the rounds (median)':>29}")
        for k, t in figures["this"].items():
            b = figures["base"].get(k)
            if not b:
                continue
            ratios = [x / y for x, y in zip(t, b)]
            print(f"{k:52} {min(b):10.1f} {min(t):10.1f} {min(t) / min(b):6.3f} "
                  f"{statistics.median(ratios):29.3f}")
        return
    rounds = args.rounds or 8
    figures = {"base": {}, "this": {}}
    for r in range(rounds):
        for side, (binary, tree) in sides.items():
            got = {}
            for case in cases:
                got.update(case_figures(binary, tree, case))
            for model in flights[side]:
                got.update(flight_figure(binary, tree, model, args.rtol, args.interval))
            for k, v in got.items():
                figures[side].setdefault(k, []).append(v)
        print(f"round {r + 1}/{rounds} done", file=sys.stderr)
    print(f"base {args.base} ({base_sha}) vs this checkout, {rounds} alternating rounds")
    print(f"{'figure':52} {'base min':>10} {'this min':>10} {'ratio':>6} "
          f"{'base med':>10} {'this med':>10} {'ratio':>6}")
    for k in figures["this"]:
        # A figure the base revision does not print compares with its derivative evaluation.
        b = figures["base"].get(k) or figures["base"].get(k.replace("trial-stage", "derivative"))
        t = figures["this"][k]
        bm, tm = min(b), min(t)
        bd, td = statistics.median(b), statistics.median(t)
        digits = 3 if max(b + t) < 10 else 1
        print(f"{k:52} {bm:10.{digits}f} {tm:10.{digits}f} {tm / bm:6.3f} "
              f"{bd:10.{digits}f} {td:10.{digits}f} {td / bd:6.3f}")


if __name__ == "__main__":
    main()
