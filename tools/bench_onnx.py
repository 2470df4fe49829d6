#!/usr/bin/env python3
"""ONNX Runtime as a benchmark peer: the forward latency of an ONNX model at one batch size on
the CPU, `--threads` intra-op threads (one inter-op), median of `--runs` after `--warmup`,
input uniform in [-1, 1]. Prints JSON lines: {"type": "config", ...} then {"type": "best",
"runtime": "onnxruntime", "batch", "median_ms"}, or {"type": "skip", "why"} when onnxruntime
is not importable (bench/setup-peers installs it into build/bench-venv)."""
import argparse
import json
import time

import numpy as np


def main():
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("model")
    p.add_argument("--batch", type=int, default=100)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--runs", type=int, default=7)
    p.add_argument("--warmup", type=int, default=2)
    a = p.parse_args()
    try:
        import onnxruntime as ort
    except ImportError as e:
        print(json.dumps({"type": "skip", "why": f"onnxruntime is not installed ({e}); run bench/setup-peers"}))
        return
    o = ort.SessionOptions()
    o.intra_op_num_threads = a.threads
    o.inter_op_num_threads = 1
    s = ort.InferenceSession(a.model, o, providers=["CPUExecutionProvider"])
    i = s.get_inputs()[0]
    shape = [a.batch if not isinstance(d, int) else d for d in i.shape]
    shape[0] = a.batch
    x = np.random.default_rng(7).uniform(-1, 1, shape).astype(np.float32)
    print(json.dumps({"type": "config", "runtime": "onnxruntime", "version": ort.__version__, "threads": a.threads,
                      "model": a.model, "input": shape}), flush=True)
    for _ in range(a.warmup):
        s.run(None, {i.name: x})
    t = []
    for _ in range(a.runs):
        t0 = time.perf_counter()
        s.run(None, {i.name: x})
        t.append((time.perf_counter() - t0) * 1e3)
    print(json.dumps({"type": "best", "runtime": "onnxruntime", "batch": a.batch, "median_ms": float(np.median(t))}))


if __name__ == "__main__":
    main()
