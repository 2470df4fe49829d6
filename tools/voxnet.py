#!/usr/bin/python3
"""VoxNet, VoxNet-LZ1 and VoxNet-LZ2 (thesis ch. 4.3.2, 4.4.1, 4.4.3) in PyTorch, with
seeded random weights: ONNX export and reference inputs/outputs for umwelt's tests.

    /usr/bin/python3 tools/voxnet.py generate --out build/voxnet   # what the build runs
    /usr/bin/python3 tools/voxnet.py all    --out DIR    # generate, then check
    /usr/bin/python3 tools/voxnet.py export --out DIR [--opset 13] [--models voxnet,lz1,lz2]
    /usr/bin/python3 tools/voxnet.py refs   --out DIR [--batches 1,7]
    /usr/bin/python3 tools/voxnet.py check  --out DIR

Layout of DIR: see tools/README.md. Everything written is generated; never commit it.
"""
import argparse
import json
import os
import sys

import numpy as np
import torch
from torch import nn

SEED = 20161  # weights of model m use SEED + index of m in MODELS
EDGE = 32     # input grid edge, voxels


def conv(c_in, filters, size, stride):
    """C(f, d, s): convolution followed by leaky ReLU 0.1 (thesis 4.3.2)."""
    return [nn.Conv3d(c_in, filters, size, stride), nn.LeakyReLU(0.1)]


def head(features, hidden, classes):
    """FC(n) with ReLU, then the output FC(K) with softmax over classes."""
    return [nn.Flatten(), nn.Linear(features, hidden), nn.ReLU(), nn.Linear(hidden, classes), nn.Softmax(dim=1)]


def voxnet(classes=10):
    # C(32,5,2)-C(32,3,1)-P(2)-FC(128)-FC(K): 32 -> 14 -> 12 -> 6
    return nn.Sequential(*conv(1, 32, 5, 2), *conv(32, 32, 3, 1), nn.MaxPool3d(2), *head(32 * 6**3, 128, classes))


def voxnet_lz1(classes=2):
    # C(64,7,1)-P(4)-FC(512)-FC(2): 32 -> 26 -> 6 (floor)
    return nn.Sequential(*conv(1, 64, 7, 1), nn.MaxPool3d(4), *head(64 * 6**3, 512, classes))


def voxnet_lz2(classes=2):
    # C(32,7,1)-P(2)-C(64,5,1)-P(2)-FC(512)-FC(2): 32 -> 26 -> 13 -> 9 -> 4
    return nn.Sequential(*conv(1, 32, 7, 1), nn.MaxPool3d(2), *conv(32, 64, 5, 1), nn.MaxPool3d(2),
                         *head(64 * 4**3, 512, classes))


MODELS = {"voxnet": voxnet, "lz1": voxnet_lz1, "lz2": voxnet_lz2}


def build(name):
    """The model `name` in eval mode with seeded random weights. Variance-preserving
    (He) init rather than PyTorch's default, which shrinks the activations layer by
    layer until every output is ~1/K: references that near-uniform would let a
    mis-wired network pass a comparison of probabilities."""
    torch.manual_seed(SEED + list(MODELS).index(name))
    model = MODELS[name]().eval()
    layers = [m for m in model if isinstance(m, (nn.Conv3d, nn.Linear))]
    for i, m in enumerate(layers):
        if i + 1 < len(layers):
            nonlinearity = "leaky_relu" if isinstance(m, nn.Conv3d) else "relu"
            nn.init.kaiming_normal_(m.weight, a=0.1, nonlinearity=nonlinearity)
        else:  # output logits with a spread of a few units
            nn.init.normal_(m.weight, std=2.0 / m.weight.shape[1] ** 0.5)
        nn.init.uniform_(m.bias, -0.1, 0.1)
    return model


def occupancy_grids(batch, seed):
    """[batch, 1, 32, 32, 32] f32 in [-1, 1] shaped like the network input (mu - 0.5) * 2:
    an uneven ground surface and a few boxes are occupied (near 1), the air above them
    is free (near -1), everything below the surface is unknown (0), with noise."""
    rng = np.random.default_rng(seed)
    z, y, x = np.meshgrid(*(np.arange(EDGE),) * 3, indexing="ij")
    grids = np.zeros((batch, 1, EDGE, EDGE, EDGE), np.float32)
    for n in range(batch):
        phase = rng.uniform(0, 2 * np.pi, 2)
        ground = 8 + 2 * np.sin(x / 5 + phase[0]) + 2 * np.cos(y / 7 + phase[1])
        g = np.where(z > ground + 1, -0.9, np.where(z >= ground, 0.9, 0.0))
        for _ in range(rng.integers(0, 4)):
            lo = rng.integers(4, 24, 3)
            hi = lo + rng.integers(2, 8, 3)
            inside = (x >= lo[0]) & (x < hi[0]) & (y >= lo[1]) & (y < hi[1]) & (z >= 8) & (z < 8 + hi[2] - lo[2])
            g = np.where(inside, 0.95, g)
        g = g + rng.normal(0, 0.05, g.shape)
        grids[n, 0] = np.clip(g, -1, 1)
    return grids


def onnx_name(name, opset):
    return f"{name}.opset{opset}.onnx"


def export(out, models, opset):
    os.makedirs(out, exist_ok=True)
    for name in models:
        model = build(name)
        path = os.path.join(out, onnx_name(name, opset))
        x = torch.from_numpy(occupancy_grids(1, 0))
        # Batch is dynamic: the executor chooses it at run time.
        torch.onnx.export(model, x, path, opset_version=opset, input_names=["input"], output_names=["probabilities"],
                          dynamic_axes={"input": {0: "N"}, "probabilities": {0: "N"}}, do_constant_folding=True)
        print(f"wrote {path}")


def refs(out, models, batches):
    """Inputs and eager PyTorch outputs, in f32 (as PyTorch runs it) and in f64 (the
    same weights in double: close to exact, for tolerance bounds)."""
    os.makedirs(out, exist_ok=True)
    manifest = {"seed": SEED, "models": {}}
    for name in models:
        model = build(name)
        entry = {"classes": None, "batches": {}}
        for b in batches:
            x = occupancy_grids(b, 1000 + b)
            with torch.no_grad():
                y32 = model(torch.from_numpy(x)).numpy()
                y64 = model.double()(torch.from_numpy(x).double()).numpy()
                model.float()
            files = {"input": f"{name}.input.b{b}.npy", "output": f"{name}.output.b{b}.npy",
                     "output_f64": f"{name}.output_f64.b{b}.npy"}
            np.save(os.path.join(out, files["input"]), x)
            np.save(os.path.join(out, files["output"]), y32.astype(np.float32))
            np.save(os.path.join(out, files["output_f64"]), y64)
            entry["classes"] = int(y32.shape[1])
            entry["batches"][str(b)] = files
            print(f"wrote {name} batch {b}: input {list(x.shape)}, output {list(y32.shape)}")
        manifest["models"][name] = entry
    with open(os.path.join(out, "manifest.json"), "w") as f:
        json.dump(manifest, f, indent=1)


# ---- check: the exported graphs, run by a small NumPy interpreter -------------------
# Debian ships no ONNX runtime for Python 3 (no onnxruntime, and onnx 1.12 has no
# onnx.reference), so `check` evaluates the few ops these models export with NumPy:
# an independent reading of the ONNX semantics, not of PyTorch's.
def _conv(x, w, b, attrs):
    strides = attrs.get("strides", [1, 1, 1])
    pads = attrs.get("pads", [0] * 6)
    dil = attrs.get("dilations", [1, 1, 1])
    if attrs.get("group", 1) != 1 or any(d != 1 for d in dil):
        raise ValueError("check: only group 1, dilation 1 convolutions are interpreted")
    x = np.pad(x, [(0, 0), (0, 0)] + [(pads[i], pads[i + 3]) for i in range(3)])
    k = w.shape[2:]
    win = np.lib.stride_tricks.sliding_window_view(x, k, axis=(2, 3, 4))
    win = win[:, :, ::strides[0], ::strides[1], ::strides[2]]
    y = np.einsum("ncdhwijk,fcijk->nfdhw", win, w, optimize=True)
    return y + b.reshape(1, -1, 1, 1, 1)


def _maxpool(x, attrs):
    k, s = attrs["kernel_shape"], attrs.get("strides", attrs["kernel_shape"])
    if any(attrs.get("pads", [0])) or attrs.get("ceil_mode", 0):
        raise ValueError("check: only unpadded floor-mode MaxPool is interpreted")
    win = np.lib.stride_tricks.sliding_window_view(x, k, axis=(2, 3, 4))[:, :, ::s[0], ::s[1], ::s[2]]
    return win.max(axis=(5, 6, 7))


def run_onnx(model, x):
    import onnx
    from onnx import numpy_helper
    values = {t.name: numpy_helper.to_array(t).astype(np.float64) for t in model.graph.initializer}
    values[model.graph.input[0].name] = x.astype(np.float64)
    for node in model.graph.node:
        a = {at.name: onnx.helper.get_attribute_value(at) for at in node.attribute}
        i = [values[n] for n in node.input if n]
        op = node.op_type
        if op == "Conv":
            y = _conv(i[0], i[1], i[2] if len(i) > 2 else np.zeros(i[1].shape[0]), a)
        elif op == "LeakyRelu":
            y = np.where(i[0] >= 0, i[0], a.get("alpha", 0.01) * i[0])
        elif op == "Relu":
            y = np.maximum(i[0], 0)
        elif op == "MaxPool":
            y = _maxpool(i[0], a)
        elif op == "Flatten":
            axis = a.get("axis", 1)
            y = i[0].reshape(int(np.prod(i[0].shape[:axis])), -1)
        elif op == "Gemm":
            A = i[0].T if a.get("transA", 0) else i[0]
            B = i[1].T if a.get("transB", 0) else i[1]
            y = a.get("alpha", 1.0) * A @ B + (a.get("beta", 1.0) * i[2] if len(i) > 2 else 0)
        elif op == "Softmax":
            # Before opset 13 the axis coerces the input to 2-D; the same for these [N, K] outputs.
            z = i[0] - i[0].max(axis=a.get("axis", 1 if model.opset_import[0].version < 13 else -1), keepdims=True)
            y = np.exp(z) / np.exp(z).sum(axis=1, keepdims=True)
        else:
            raise ValueError(f"check: node {node.name} op {op} is not interpreted")
        values[node.output[0]] = y
    return values[model.graph.output[0].name]


def check(out):
    import onnx
    files = sorted(f for f in os.listdir(out) if f.endswith(".onnx"))
    if not files:
        sys.exit(f"check: no .onnx files in {out}; run `export` first")
    worst = 0.0
    for f in files:
        model = onnx.load(os.path.join(out, f))
        onnx.checker.check_model(model, full_check=True)
        name = f.split(".")[0]
        x = occupancy_grids(2, 7)
        with torch.no_grad():
            want = build(name).double()(torch.from_numpy(x).double()).numpy()
        got = run_onnx(model, x)
        err = float(np.abs(got - want).max())
        worst = max(worst, err)
        ops = sorted({n.op_type for n in model.graph.node})
        print(f"{f}: checker ok, opset {model.opset_import[0].version}, ops {','.join(ops)}; "
              f"max |onnx(NumPy) - eager| = {err:.2e} on batch 2 (f64)")
        # Both sides run the same f32 weights in f64 (~1e-9 apart after 3-4 layers of
        # large activations); a mis-read attribute or layer moves probabilities by >> 1e-3.
        if not err <= 1e-6:
            sys.exit(f"check: {f} does not compute what the eager model computes")
    print(f"check: {len(files)} models ok (worst {worst:.2e})")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("command", choices=["export", "refs", "check", "generate", "all"],
                   help="generate = export at opsets 13 and 9 + refs; all = generate + check")
    p.add_argument("--out", required=True, help="output folder (in the build tree)")
    p.add_argument("--opset", type=int, default=13, help="ONNX opset of `export` (default 13)")
    p.add_argument("--models", default=",".join(MODELS), help="comma separated subset of " + ",".join(MODELS))
    p.add_argument("--batches", default="1,7", help="batch sizes of `refs` (default 1,7)")
    args = p.parse_args()
    models = [m for m in args.models.split(",") if m]
    for m in models:
        if m not in MODELS:
            p.error(f"unknown model {m}")
    torch.set_num_threads(1)  # deterministic reference numbers; the build runs other jobs
    generate = args.command in ("generate", "all")
    if args.command == "export":
        export(args.out, models, args.opset)
    if generate:
        export(args.out, models, 13)
        export(args.out, models, 9)  # the legacy attribute paths of older exports
    if args.command == "refs" or generate:
        refs(args.out, models, [int(b) for b in args.batches.split(",")])
    if args.command in ("check", "all"):
        check(args.out)


if __name__ == "__main__":
    main()
