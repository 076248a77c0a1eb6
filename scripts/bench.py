#!/usr/bin/env python3
"""Whole-realization benchmark of the two engines, side by side (called by scripts/bench.sh).

For each preset and seed the fast and the reference engine run back to back, each under
`/usr/bin/time -v` (peak resident memory: its "Maximum resident set size"); CPU and wall
times come from os.wait4 on that process, to the microsecond.

The engines use the random stream differently, so one seed gives two different, equally
distributed packings: the two engines' times are independent samples, not pairs. The
speed-up is therefore the ratio of the medians, median(reference) / median(fast), with a 95%
percentile bootstrap interval (each engine's times resampled on their own, 2,000 times, from
a fixed seed, so the interval is a function of the times alone).
"""
import json, os, random, re, statistics as st, subprocess, sys, tempfile, time

# bench.sh sets BIN; run directly, the binary is where cargo puts it.
BIN = os.environ.get("BIN") or os.path.join(os.environ.get("CARGO_TARGET_DIR") or "target", "release", "sweep")
RUNS = int(os.environ.get("RUNS", "5"))
PRESETS = [("fine", "I", False), ("bimodal1", "I", False), ("bimodal1", "II", True), ("bimodal3", "VI", True)]
# ONLY="bimodal3 VI press" (or a comma-separated list of such names) times those presets alone.
ONLY = [o.strip() for o in os.environ.get("ONLY", "").split(",") if o.strip()]


def run(powder, case, press, seed, engine, out):
    cmd = ["/usr/bin/time", "-v", BIN, "single", "--powder", powder, "--case", case,
           "--seed", str(seed), "--engine", engine, "--out", out,
           # The realization alone: generation and voxel fractions, not the R13-R16 analyses.
           "--no-rdf", "--no-correlation", "--no-orientation", "--no-kinetics"] + (["--pressure"] if press else [])
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    err = p.stderr.read()
    _, status, usage = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t0
    if status != 0:
        sys.exit(f"failed: {' '.join(cmd)}\n{err}")
    rss_kib = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", err).group(1))
    with open(os.path.join(out, "result.json")) as f:
        generation = json.load(f)["elapsed_s"]
    return wall, usage.ru_utime + usage.ru_stime, rss_kib / 1024, generation


def speedup(ref, fast, resamples=2000):
    """median(ref) / median(fast) and its 95% percentile bootstrap interval."""
    rng = random.Random(0)
    ratio = lambda r, f: st.median(r) / max(st.median(f), 1e-6)
    boot = sorted(ratio(rng.choices(ref, k=len(ref)), rng.choices(fast, k=len(fast))) for _ in range(resamples))
    return ratio(ref, fast), boot[int(0.025 * resamples)], boot[int(0.975 * resamples) - 1]


def main():
    cpu = open("/proc/cpuinfo").read()
    model = re.search(r"model name\s*: (.*)", cpu)
    print(f"machine: {os.cpu_count()} cores, {model.group(1) if model else 'unknown cpu'}")
    print(f"binary:  {BIN}; {RUNS} seeds per preset and engine\n")
    print(f"{'preset':<20} {'fast_cpu_s':>10} {'ref_cpu_s':>10} {'speedup':>8} {'lo95':>6} {'hi95':>6} "
          f"{'gen_speedup':>11} {'lo95':>6} {'hi95':>6} {'fast_MiB':>9} {'ref_MiB':>8}")
    with tempfile.TemporaryDirectory() as tmp:
        names = {f"{p} {c} {'press' if x else 'std'}" for p, c, x in PRESETS}
        unknown = [o for o in ONLY if o not in names]
        if unknown:
            sys.exit(f"ONLY: unknown preset {unknown[0]!r}; the presets are {', '.join(sorted(names))}")
        for powder, case, press in PRESETS:
            if ONLY and f"{powder} {case} {'press' if press else 'std'}" not in ONLY:
                continue
            fast, ref = [], []
            for seed in range(1, RUNS + 1):
                fast.append(run(powder, case, press, seed, "fast", f"{tmp}/f"))
                ref.append(run(powder, case, press, seed, "reference", f"{tmp}/r"))
            cpu, cpu_lo, cpu_hi = speedup([r[1] for r in ref], [f[1] for f in fast])
            gen, gen_lo, gen_hi = speedup([r[3] for r in ref], [f[3] for f in fast])
            name = f"{powder} {case} {'press' if press else 'std'}"
            print(f"{name:<20} {st.median(f[1] for f in fast):10.3f} {st.median(r[1] for r in ref):10.3f} "
                  f"{cpu:7.1f}x {cpu_lo:5.1f}x {cpu_hi:5.1f}x {gen:10.1f}x {gen_lo:5.1f}x {gen_hi:5.1f}x "
                  f"{max(f[2] for f in fast):9.1f} {max(r[2] for r in ref):8.1f}", flush=True)
    print("\ncpu_s: median CPU seconds (user + system) of the whole process; speedup: median reference CPU")
    print("time / median fast CPU time of the whole process, with its 95% bootstrap interval (lo95, hi95);")
    print("gen_speedup: the same for the generation alone (result.json's elapsed_s: the insertion loop and")
    print("the pressure step, without the voxel fractions both engines share); MiB: largest peak resident")
    print("set over the seeds.")


if __name__ == "__main__":
    main()
