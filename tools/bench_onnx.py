#!/usr/bin/env python3
"""ONNX Runtime or OpenVINO as a benchmark peer: the forward latency of an ONNX model at one
batch size on the CPU, `--threads` threads (ONNX Runtime: intra-op, one inter-op; OpenVINO:
INFERENCE_NUM_THREADS with the latency hint), median of `--runs` after `--warmup`, input
uniform in [-1, 1], f32 throughout. Prints JSON lines: {"type": "config", ...} then
{"type": "best", "runtime", "batch", "median_ms"}, or {"type": "skip", "why"} when the runtime
is not importable (bench/setup-peers installs both into build/bench-venv)."""
import argparse
import json
import time

import numpy as np


def onnxruntime_session(model, threads):
    import onnxruntime as ort
    o = ort.SessionOptions()
    o.intra_op_num_threads = threads
    o.inter_op_num_threads = 1
    s = ort.InferenceSession(model, o, providers=["CPUExecutionProvider"])
    i = s.get_inputs()[0]
    return ort.__version__, list(i.shape), lambda x: s.run(None, {i.name: x})


def openvino_session(model, threads, batch):
    import openvino as ov
    core = ov.Core()
    m = core.read_model(model)
    shape = [d.get_length() if d.is_static else batch for d in m.inputs[0].get_partial_shape()]
    shape[0] = batch
    m.reshape({m.inputs[0]: shape})
    c = core.compile_model(m, "CPU", {"INFERENCE_NUM_THREADS": threads, "PERFORMANCE_HINT": "LATENCY",
                                      "INFERENCE_PRECISION_HINT": "f32"})
    r = c.create_infer_request()
    return ov.__version__, shape, lambda x: r.infer({0: x})


def main():
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("model")
    p.add_argument("--runtime", choices=["onnxruntime", "openvino"], default="onnxruntime")
    p.add_argument("--batch", type=int, default=100)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--runs", type=int, default=7)
    p.add_argument("--warmup", type=int, default=2)
    a = p.parse_args()
    try:
        if a.runtime == "onnxruntime":
            version, shape, run = onnxruntime_session(a.model, a.threads)
        else:
            version, shape, run = openvino_session(a.model, a.threads, a.batch)
    except ImportError as e:
        print(json.dumps({"type": "skip", "why": f"{a.runtime} is not installed ({e}); run bench/setup-peers"}))
        return
    shape = [a.batch if not isinstance(d, int) else d for d in shape]
    shape[0] = a.batch
    x = np.random.default_rng(7).uniform(-1, 1, shape).astype(np.float32)
    print(json.dumps({"type": "config", "runtime": a.runtime, "version": version, "threads": a.threads,
                      "model": a.model, "input": shape}), flush=True)
    for _ in range(a.warmup):
        run(x)
    t = []
    for _ in range(a.runs):
        t0 = time.perf_counter()
        run(x)
        t.append((time.perf_counter() - t0) * 1e3)
    print(json.dumps({"type": "best", "runtime": a.runtime, "batch": a.batch, "median_ms": float(np.median(t))}))


if __name__ == "__main__":
    main()
