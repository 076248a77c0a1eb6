#!/usr/bin/env python3
"""Whole-realization benchmark of the two engines, side by side (called by scripts/bench.sh).

For each preset and seed the fast and the reference engine run back to back, each under
`/usr/bin/time -v` (peak resident memory: its "Maximum resident set size"); CPU and wall
times come from os.wait4 on that process, to the microsecond. The speed-up is the median
over seeds of reference/fast CPU time (the engines use the random stream differently, so a
seed gives two different, equally distributed packings).
"""
import json, os, re, statistics as st, subprocess, sys, tempfile, time

BIN = os.environ.get("BIN", "target/release/sweep")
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


def main():
    cpu = open("/proc/cpuinfo").read()
    model = re.search(r"model name\s*: (.*)", cpu)
    print(f"machine: {os.cpu_count()} cores, {model.group(1) if model else 'unknown cpu'}")
    print(f"binary:  {BIN}; {RUNS} seeds per preset and engine\n")
    print(f"{'preset':<20} {'fast_cpu_s':>10} {'ref_cpu_s':>10} {'speedup':>8} {'min':>6} {'max':>6} "
          f"{'gen_speedup':>11} {'fast_MiB':>9} {'ref_MiB':>8}")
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
            ratios = [r[1] / max(f[1], 1e-6) for f, r in zip(fast, ref)]
            gen = [r[3] / max(f[3], 1e-6) for f, r in zip(fast, ref)]
            name = f"{powder} {case} {'press' if press else 'std'}"
            print(f"{name:<20} {st.median(f[1] for f in fast):10.3f} {st.median(r[1] for r in ref):10.3f} "
                  f"{st.median(ratios):7.1f}x {min(ratios):5.1f}x {max(ratios):5.1f}x {st.median(gen):10.1f}x "
                  f"{max(f[2] for f in fast):9.1f} {max(r[2] for r in ref):8.1f}", flush=True)
    print("\ncpu_s: median CPU seconds (user + system) of the whole process; speedup: median over seeds of")
    print("reference / fast CPU time of the whole process (min, max beside it); gen_speedup: the same for")
    print("the generation alone (result.json's elapsed_s: the insertion loop and the pressure step, without")
    print("the voxel fractions both engines share); MiB: largest peak resident set over the seeds.")


if __name__ == "__main__":
    main()
