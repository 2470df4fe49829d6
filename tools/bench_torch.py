#!/usr/bin/python3
"""The PyTorch peer for whole networks: forward latency of VoxNet, VoxNet-LZ1 and
VoxNet-LZ2 (tools/voxnet.py, same weights) at batch 1 and 100, or of the 2D networks of
tools/segnets.py (`--models darkfcn,enet,...`, at their own input and batch), eager and
TorchScript (freeze + optimize_for_inference), on a pinned configuration:

- N threads (default 2), OpenBLAS as the BLAS (Debian's torch loads the reference BLAS
  by default), OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE unset — for this process only;
- glibc told to keep freed memory (MALLOC_MMAP_THRESHOLD_, MALLOC_TRIM_THRESHOLD_,
  MALLOC_TOP_PAD_), since page faults on fresh activations dominate large batches here.

The script re-executes itself once with that environment. Output: JSON lines on stdout
(one "config" line, one "result" per model/batch/mode, one "best" per model/batch, the
faster mode), a readable table on stderr:

    /usr/bin/python3 tools/bench_torch.py [--threads 2] [--batches 1,100] [--runs 7]
    /usr/bin/python3 tools/bench_torch.py --blas default --malloc default   # Debian's defaults
"""
import argparse
import json
import os
import platform
import resource
import statistics
import sys
import time

OPENBLAS_DIR = "/usr/lib/x86_64-linux-gnu/openblas-pthread"
# Larger than any activation of these networks at batch 100 (LZ1: 450 MB): allocations
# come from the heap, and freed memory stays there for the next forward.
MALLOC_KEEP = {"MALLOC_MMAP_THRESHOLD_": str(4 << 30), "MALLOC_TRIM_THRESHOLD_": str(64 << 30),
               "MALLOC_TOP_PAD_": str(1 << 30)}
CHILD_MARK = "UMWELT_BENCH_TORCH_CONFIGURED"


def parse_args():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--batches", default="1,100")
    p.add_argument("--models", default="voxnet,lz1,lz2")
    p.add_argument("--modes", default="eager,torchscript")
    p.add_argument("--runs", type=int, default=7, help="timed forwards per case; the median is reported")
    p.add_argument("--warmup", type=int, default=3, help="untimed forwards first (TorchScript profiles in them)")
    p.add_argument("--blas", choices=["openblas", "default"], default="openblas")
    p.add_argument("--malloc", choices=["keep", "default"], default="keep")
    return p.parse_args()


def reexec_configured(args):
    """Sets the environment that must exist before the process starts (the dynamic
    loader's search path, glibc's malloc tunables) and runs this script again."""
    env = dict(os.environ)
    env[CHILD_MARK] = "1"
    if args.blas == "openblas":
        if not os.path.exists(os.path.join(OPENBLAS_DIR, "libblas.so.3")):
            sys.exit(f"bench_torch: {OPENBLAS_DIR}/libblas.so.3 missing (install libopenblas0-pthread)")
        env["LD_LIBRARY_PATH"] = OPENBLAS_DIR + (":" + env["LD_LIBRARY_PATH"] if env.get("LD_LIBRARY_PATH") else "")
        env.pop("OPENBLAS_CORETYPE", None)
        env.pop("OPENBLAS_L2_SIZE", None)
    if args.malloc == "keep":
        env.update(MALLOC_KEEP)
    os.execve(sys.executable, [sys.executable] + sys.argv, env)


def loaded_blas():
    with open("/proc/self/maps") as f:
        paths = {line.split()[-1] for line in f if "blas" in line and "/" in line}
    return sorted(paths)


def cpu_model():
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor()


def emit(record):
    print(json.dumps(record), flush=True)


def time_forwards(fn, x, runs, warmup):
    import torch
    with torch.no_grad():
        for _ in range(warmup):
            fn(x)
        times, faults = [], []
        for _ in range(runs):
            f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
            t0 = time.perf_counter()
            fn(x)
            times.append(time.perf_counter() - t0)
            faults.append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0)
    return times, faults


def main():
    args = parse_args()
    if os.environ.get(CHILD_MARK) != "1":
        reexec_configured(args)

    import torch
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import segnets
    import voxnet

    torch.set_num_threads(args.threads)
    torch.set_num_interop_threads(1)
    emit({"type": "config", "peer": "pytorch", "torch": torch.__version__, "threads": torch.get_num_threads(),
          "blas": loaded_blas(), "blas_choice": args.blas, "mkldnn": torch.backends.mkldnn.enabled and torch.backends.mkldnn.is_available(),
          "malloc_env": {k: os.environ[k] for k in MALLOC_KEEP if k in os.environ},
          "openblas_coretype": os.environ.get("OPENBLAS_CORETYPE"), "machine": cpu_model(),
          "hardware_threads": os.cpu_count(), "load_average": os.getloadavg()[0], "runs": args.runs,
          "warmup": args.warmup})
    if os.getloadavg()[0] > (os.cpu_count() or 1):
        print(f"bench_torch: warning: load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} hardware threads; "
              "multi-threaded timings are noisy (OpenMP barriers wait for preempted threads)", file=sys.stderr)
    rows = []
    for name in args.models.split(","):
        seg = name in segnets.MODELS
        eager = segnets.build(name) if seg else voxnet.build(name)
        with torch.no_grad():
            example = torch.from_numpy(segnets.images(name, 0) if seg else voxnet.occupancy_grids(1, 0))
            # The 2D networks return pooling indices between blocks: traced, not scripted.
            graph = torch.jit.trace(eager, example) if seg else torch.jit.script(eager)
            scripted = torch.jit.optimize_for_inference(torch.jit.freeze(graph))
        fns = {"eager": eager, "torchscript": scripted}
        batches = [segnets.MODELS[name][3]] if seg else [int(b) for b in args.batches.split(",")]
        for batch in batches:
            x = torch.from_numpy(segnets.images(name, 1000) if seg else voxnet.occupancy_grids(batch, 1000 + batch))
            best = None
            for mode in args.modes.split(","):
                times, faults = time_forwards(fns[mode], x, args.runs, args.warmup)
                rec = {"type": "result", "model": name, "batch": batch, "mode": mode,
                       "median_ms": 1e3 * statistics.median(times), "min_ms": 1e3 * min(times),
                       "runs": len(times), "minor_faults_per_run": statistics.median(faults)}
                emit(rec)
                rows.append(rec)
                if best is None or rec["median_ms"] < best["median_ms"]:
                    best = rec
            emit({"type": "best", "model": name, "batch": batch, "mode": best["mode"], "median_ms": best["median_ms"],
                  "ms_per_sample": best["median_ms"] / batch})
        del example

    print(f"\nPyTorch {torch.__version__} peer, {torch.get_num_threads()} threads, BLAS {', '.join(loaded_blas())}, "
          f"malloc {args.malloc}; median of {args.runs} after {args.warmup} warm-up", file=sys.stderr)
    print(f"{'model':8} {'batch':>5} {'mode':12} {'median ms':>10} {'ms/sample':>10} {'faults/run':>11}", file=sys.stderr)
    for r in rows:
        print(f"{r['model']:8} {r['batch']:5} {r['mode']:12} {r['median_ms']:10.2f} {r['median_ms'] / r['batch']:10.3f} "
              f"{r['minor_faults_per_run']:11.0f}", file=sys.stderr)


if __name__ == "__main__":
    main()
