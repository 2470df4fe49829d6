#!/usr/bin/python3
"""Trains dark-fcn and cnns-fcn (thesis 5.3.2, tools/segnets.py) on `umwelt simulate trail`
images, exports them as ONNX for umwelt and evaluates them beside thesis Table 5.4.

    /usr/bin/python3 tools/trail_train.py all --umwelt build/host/umwelt --out DIR [--profile ci|demo|full] [--fresh]
    /usr/bin/python3 tools/trail_train.py data --umwelt BIN --out DIR [--train-seeds 1,2] [--validation-seeds 101] ...
    /usr/bin/python3 tools/trail_train.py train --data DIR --model darkfcn|cnnsfcn --out MODELDIR [--size 300] ...
    /usr/bin/python3 tools/trail_train.py export --data DIR --model darkfcn --out MODELDIR   (train exports too)
    /usr/bin/python3 tools/trail_train.py eval --data DIR --model darkfcn --out MODELDIR
    /usr/bin/python3 tools/trail_train.py check --out MODELDIR [--min-miou 0.3] ...

Input convention (written into every exported model's metadata, docs/SEGMENTATION.md,
"Training on simulated trails"): the 640 x 480 camera image, RGB, resized to the network's input
with bilinear interpolation (half-pixel centres, no antialiasing), then (pixel - input_mean) /
input_std per channel in 0..255 units; the output is class logits; output pixel (i, j) of an
[h, w] output looks at the point x0 + (j + 0.5) (x1 - x0) / w, y0 + (i + 0.5) (y1 - y0) / h of
the frame, (x0, y0, x1, y1) = `output_box` times the frame's width and height. Nothing written is committed.
"""
import argparse
import json
import os
import subprocess
import sys
import time
import types
import warnings

import numpy as np
import torch
import torch.nn.functional as F
from PIL import Image

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import segnets  # noqa: E402  (the network definitions)

CLASSES = segnets.TRAIL.split(",")  # Table 5.4, the simulator's label ids 0..7
FRAME_W, FRAME_H = 640, 480
MEAN = (123.675, 116.28, 103.53)  # ImageNet's RGB statistics in 0..255 (umwelt segment's default)
STD = (58.395, 57.12, 57.375)
REFERENCE_FRAMES = 2  # validation frames whose input and logits the C++ test compares
# Table 5.4 (YCOR), percent.
THESIS = {"darkfcn": [46.24, 71.25, 41.35, 0.0, 29.74, 28.17, 80.15, 91.45, 48.54, 63.62],
          "cnnsfcn": [46.70, 64.03, 38.29, 0.0, 32.74, 24.32, 79.15, 88.01, 46.66, 61.31]}
THESIS_MODE_ERROR = 0.51  # the pixelwise-mode baseline's error rate on YCOR

# Profiles of `all`: simulated seeds, frames per seed and the stride between kept frames,
# network input sizes, optimiser steps and minibatch. `ci` must learn clearly in a minute or
# two on 2 cores: smaller inputs than the thesis's (the networks are fully convolutional;
# dark-fcn at 128 is 128 -> 128, cnns-fcn at 99 is 99 -> 37) and a few hundred image-steps.
# `full` is the thesis's sizes (300 and 227) on ~200 training frames.
PROFILES = {
    "ci": {"train_seeds": [1, 2, 3, 4, 5, 6], "validation_seeds": [101, 102], "frames": 9, "every": 4,
           "models": {"darkfcn": {"size": 128, "steps": 100, "batch": 4}}},
    "demo": {"train_seeds": list(range(1, 9)), "validation_seeds": [101, 102], "frames": 13, "every": 3,
             "models": {"darkfcn": {"size": 300, "steps": 100, "batch": 4}}},
    "full": {"train_seeds": list(range(1, 21)), "validation_seeds": [101, 102, 103, 104], "frames": 41, "every": 4,
             "models": {"darkfcn": {"size": 300, "steps": 1500, "batch": 8},
                        "cnnsfcn": {"size": 227, "steps": 1500, "batch": 8}}},
}
LEARNING_RATE = 1e-3  # Adam (the thesis: SGD at 1e-4 for two days on a GPU; not affordable here)
WEIGHT_DECAY = 5e-4  # the thesis's L2 factor


# ---- files -----------------------------------------------------------------------------
def landing(path, write):
    """Every file all or nothing: `write(temporary path)` beside `path`, then renamed over it."""
    tmp = f"{path}.tmp{os.getpid()}"
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def write_text(path, text):
    def write(tmp):
        with open(tmp, "w") as f:
            f.write(text)
    landing(path, write)


def save_npy(path, array):
    def write(tmp):
        with open(tmp, "wb") as f:
            np.save(f, array)
    landing(path, write)


def read_json(path):
    with open(path) as f:
        return json.load(f)


# ---- data: simulated recordings ----------------------------------------------------------
def simulate(umwelt, folder, seed, frames, fresh):
    """`umwelt simulate trail` into folder unless it holds that recording already (a cache)."""
    stamp = os.path.join(folder, "trail_train.json")
    want = {"seed": seed, "frames": frames}
    if not fresh and os.path.exists(stamp) and read_json(stamp) == want:
        return
    cmd = [umwelt, "simulate", "trail", "--seed", str(seed), "--frames", str(frames), "--out", folder]
    print("trail_train: " + " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    write_text(stamp, json.dumps(want))


def data(args):
    """Simulates the seeds (two at a time: the simulator is one thread) and lists every
    `every`-th frame's image and label image in DIR/train.json and DIR/validation.json."""
    start = time.time()
    train_seeds, val_seeds = parse_ints(args.train_seeds), parse_ints(args.validation_seeds)
    if set(train_seeds) & set(val_seeds):
        sys.exit(f"trail_train: training and validation seeds overlap: {sorted(set(train_seeds) & set(val_seeds))}")
    jobs = [(s, os.path.join(args.out, "sim", f"seed{s}")) for s in train_seeds + val_seeds]
    from concurrent.futures import ThreadPoolExecutor
    with ThreadPoolExecutor(max(1, args.jobs)) as pool:
        list(pool.map(lambda j: simulate(args.umwelt, j[1], j[0], args.frames, args.fresh), jobs))
    for split, seeds in (("train", train_seeds), ("validation", val_seeds)):
        items = []
        for s in seeds:
            folder = os.path.join(args.out, "sim", f"seed{s}")
            with open(os.path.join(folder, "images.csv")) as f:
                rows = [line.strip().split(",") for line in f.readlines()[1:] if line.strip()]
            for i, (_, image, labels) in enumerate(rows):
                if i % args.every == 0:
                    items.append({"seed": s, "frame": i, "image": os.path.join(folder, image),
                                  "labels": os.path.join(folder, labels)})
        write_text(os.path.join(args.out, f"{split}.json"), json.dumps(items, indent=1))
        print(f"trail_train: {split}: {len(items)} frames of seeds {','.join(map(str, seeds))}")
    print(f"trail_train: data in {time.time() - start:.1f} s", flush=True)


# ---- the input convention --------------------------------------------------------------------
def read_frame(item):
    """(RGB uint8 [480, 640, 3], label ids uint8 [480, 640]) of one listed frame."""
    rgb = np.asarray(Image.open(item["image"]).convert("RGB"))  # the PNG holds the colours; OpenCV reads BGR
    labels = np.asarray(Image.open(item["labels"]))
    if rgb.shape != (FRAME_H, FRAME_W, 3) or labels.shape != (FRAME_H, FRAME_W):
        sys.exit(f"trail_train: {item['image']}: {rgb.shape} / {labels.shape}, not a 640 x 480 frame and its labels")
    if labels.max() >= len(CLASSES):
        sys.exit(f"trail_train: {item['labels']} holds label {labels.max()}, more than Table 5.4's 8 classes")
    return rgb, labels


def network_input(rgb, size):
    """[3, size, size] f32: bilinear (half-pixel centres, no antialiasing: OpenCV's
    INTER_LINEAR, umwelt's ops::image_input linear) of the 0..255 pixels, then normalised."""
    x = torch.from_numpy(np.ascontiguousarray(rgb.transpose(2, 0, 1))).float()[None]
    x = F.interpolate(x, size=(size, size), mode="bilinear", align_corners=False)
    mean = torch.tensor(MEAN).view(1, 3, 1, 1)
    std = torch.tensor(STD).view(1, 3, 1, 1)
    return ((x - mean) / std)[0]


def output_geometry(name, size):
    """(output height = width, output_box in frame pixels): where each output pixel looks.
    dark-fcn's output is its input grid. cnns-fcn's output is conv1's grid (its last fuse cuts
    up3 to conv1nin from the top-left): output pixel i is conv1's i, the 7 x 7 stride-2
    window centred at input pixel centre 2 i + 3.5, so the h x w outputs tile the input
    interval [2.5, 2.5 + 2 w) in steps of 2."""
    with torch.no_grad():
        out = MODELS[name]().eval()(torch.zeros(1, 3, size, size)).shape[-1]
    if name == "darkfcn":
        if out != size:
            sys.exit(f"trail_train: dark-fcn at {size} x {size} gives {out} x {out}; pick a size it maps to itself")
        box = (0.0, 0.0, float(size), float(size))
    else:
        box = (2.5, 2.5, 2.5 + 2 * out, 2.5 + 2 * out)
    sx, sy = FRAME_W / size, FRAME_H / size
    return out, (box[0] * sx, box[1] * sy, box[2] * sx, box[3] * sy)


def targets(labels, out, box):
    """[out, out] int64: the label at each output pixel's centre in the frame (nearest)."""
    x0, y0, x1, y1 = box
    xs = np.clip(np.floor(x0 + (np.arange(out) + 0.5) * (x1 - x0) / out).astype(int), 0, FRAME_W - 1)
    ys = np.clip(np.floor(y0 + (np.arange(out) + 0.5) * (y1 - y0) / out).astype(int), 0, FRAME_H - 1)
    return torch.from_numpy(labels[ys][:, xs].astype(np.int64))


def load_split(data_dir, split, name, size, flips):
    """(inputs [N, 3, S, S] f32, targets [N, o, o] int64) and, with flips, the mirrored frames
    as well (the flipped frame, resized: the same as the resized frame flipped; its targets
    sampled from the flipped label image, as cnns-fcn's box is not symmetric)."""
    items = read_json(os.path.join(data_dir, f"{split}.json"))
    out, box = output_geometry(name, size)
    xs, ys, fxs, fys = [], [], [], []
    for item in items:
        rgb, labels = read_frame(item)
        xs.append(network_input(rgb, size))
        ys.append(targets(labels, out, box))
        if flips:
            fxs.append(torch.flip(xs[-1], dims=(2,)))
            fys.append(targets(np.ascontiguousarray(labels[:, ::-1]), out, box))
    pack = (torch.stack(xs), torch.stack(ys))
    return (pack, (torch.stack(fxs), torch.stack(fys))) if flips else pack


# ---- models ------------------------------------------------------------------------------
MODELS = {"darkfcn": segnets.DarkFcn, "cnnsfcn": segnets.CnnsFcn}


def build(name, seed):
    """A fresh network from `seed` with PyTorch's default initialisation. segnets.Lrn runs
    as ONNX's LRN through an autograd.Function without a backward: training uses the same
    F.local_response_norm directly (exportable() undoes it)."""
    torch.manual_seed(seed)
    model = MODELS[name]()
    for m in model.modules():
        if isinstance(m, segnets.Lrn):
            m.forward = types.MethodType(lambda self, x: F.local_response_norm(x, *self.args), m)
    return model


def exportable(model):
    for m in model.modules():
        if isinstance(m, segnets.Lrn) and "forward" in m.__dict__:
            del m.forward
    return model


def deterministic(seed, threads):
    torch.manual_seed(seed)
    torch.set_num_threads(threads)
    torch.use_deterministic_algorithms(True)


def fit(model, train, flipped, steps, batch, seed, log=print):
    """Adam on the pixelwise cross-entropy (unweighted, as the thesis's "standard pixelwise
    cross-entropy loss"; L2 5e-4), `steps` minibatches drawn in a per-epoch shuffled order
    from the frames and their mirror images."""
    x = torch.cat([train[0], flipped[0]])
    y = torch.cat([train[1], flipped[1]])
    rng = np.random.default_rng(seed)
    opt = torch.optim.Adam(model.parameters(), lr=LEARNING_RATE, weight_decay=WEIGHT_DECAY)
    model.train()
    order, pos, recent = rng.permutation(len(x)), 0, []
    start = time.time()
    for step in range(steps):
        if pos + batch > len(order):
            order, pos = rng.permutation(len(x)), 0
        pick = torch.from_numpy(np.sort(order[pos:pos + batch]))
        pos += batch
        loss = F.cross_entropy(model(x[pick]), y[pick])
        opt.zero_grad()
        loss.backward()
        opt.step()
        recent.append(float(loss))
        if (step + 1) % max(1, steps // 10) == 0 or step + 1 == steps:
            log(f"  step {step + 1}/{steps}: mean loss {np.mean(recent):.4f} ({time.time() - start:.0f} s)", flush=True)
            recent = []
    return float(loss)


def predict(model, x, batch=4):
    model.eval()
    with torch.no_grad():
        return torch.cat([model(x[i:i + batch]).argmax(1) for i in range(0, len(x), batch)])


# ---- metrics -----------------------------------------------------------------------------
def confusion(truth, pred):
    k = len(CLASSES)
    t, p = np.asarray(truth).ravel(), np.asarray(pred).ravel()
    return np.bincount(k * t + p, minlength=k * k).reshape(k, k)  # rows: truth, columns: predicted


def scores(conf):
    """Per-class IoU (None where a class is neither present nor predicted), mIoU over the
    classes present in the truth, frequency-weighted IoU, pixel accuracy."""
    tp = np.diag(conf).astype(np.float64)
    truth, pred = conf.sum(1), conf.sum(0)
    union = truth + pred - tp
    iou = [float(tp[c] / union[c]) if union[c] > 0 else None for c in range(len(CLASSES))]
    present = [c for c in range(len(CLASSES)) if truth[c] > 0]
    freq = truth / truth.sum()
    return {"iou": dict(zip(CLASSES, iou)), "miou": float(np.mean([iou[c] for c in present])),
            "fwiou": float(sum(freq[c] * iou[c] for c in present)), "accuracy": float(tp.sum() / conf.sum()),
            "pixels": {c: int(n) for c, n in zip(CLASSES, truth)}}


def mode_baseline(train_y, val_y):
    """Per output pixel position the most frequent training label (ties: the smaller id)."""
    k = len(CLASSES)
    counts = torch.stack([(train_y == c).sum(0) for c in range(k)])
    mode = counts.argmax(0)
    return scores(confusion(val_y, mode.expand_as(val_y)))


# ---- train, export, eval ------------------------------------------------------------------
def export(model, name, size, path):
    """ONNX opset 13, `input` [1, 3, S, S] -> `logits` [1, 8, o, o], with the class names and the
    input convention as metadata props."""
    out, box = output_geometry(name, size)
    exportable(model).eval()
    x = torch.zeros(1, 3, size, size)

    def write(tmp):
        import onnx
        warnings.filterwarnings("ignore", category=torch.jit.TracerWarning)  # segnets.fuse's size tests: constants
        torch.onnx.export(model, x, tmp, opset_version=13, input_names=["input"], output_names=["logits"],
                          do_constant_folding=True)
        m = onnx.load(tmp)
        onnx.helper.set_model_props(m, metadata(box))
        onnx.save(m, tmp)
    landing(path, write)


def metadata(box):
    """The input convention as ONNX metadata props; output_box as fractions of the frame
    (box is in frame pixels), so that it holds for a camera of any size."""
    fmt = lambda v: ",".join(f"{x:.9g}" for x in v)  # noqa: E731
    fractions = (box[0] / FRAME_W, box[1] / FRAME_H, box[2] / FRAME_W, box[3] / FRAME_H)
    return {"labels": segnets.TRAIL, "input_order": "rgb", "input_mean": fmt(MEAN), "input_std": fmt(STD),
            "input_resize": "linear", "output": "logits", "output_box": fmt(fractions)}


def train(args):
    deterministic(args.seed, args.threads)
    start = time.time()
    train_set, flipped = load_split(args.data, "train", args.model, args.size, flips=True)
    val = load_split(args.data, "validation", args.model, args.size, flips=False)
    out, box = output_geometry(args.model, args.size)
    print(f"{args.model}: {len(train_set[0])} training frames (+ mirrored), {len(val[0])} validation, "
          f"input {args.size} x {args.size} -> {out} x {out}, {args.steps} steps of {args.batch}, Adam lr "
          f"{LEARNING_RATE}, {args.threads} threads (data {time.time() - start:.1f} s)", flush=True)
    model = build(args.model, args.seed)
    untrained = scores(confusion(val[1], predict(model, val[0])))
    t0 = time.time()
    loss = fit(model, train_set, flipped, args.steps, args.batch, args.seed)
    seconds = time.time() - t0
    os.makedirs(args.out, exist_ok=True)
    landing(os.path.join(args.out, f"{args.model}.pt"), lambda tmp: torch.save(model.state_dict(), tmp))
    entry = {"model": args.model, "size": args.size, "output": out, "output_box": list(box), "steps": args.steps,
             "batch": args.batch, "seed": args.seed, "final_training_loss": loss, "train_seconds": round(seconds, 1),
             "frames": {"train": len(train_set[0]), "validation": len(val[0])}, "untrained": untrained}
    write_text(os.path.join(args.out, f"{args.model}.train.json"), json.dumps(entry, indent=1))
    print(f"{args.model}: trained in {seconds:.1f} s, last loss {loss:.4f}", flush=True)
    model.eval()
    export_cmd(args, model)
    evaluate(args, model)


def trained(name, out_dir):
    """(the trained model in eval mode, its train.json) from NAME.pt."""
    info = read_json(os.path.join(out_dir, f"{name}.train.json"))
    model = build(name, 0)
    model.load_state_dict(torch.load(os.path.join(out_dir, f"{name}.pt")))
    return model.eval(), info


def export_cmd(args, model=None):
    """NAME.onnx and the C++ test's references (the first validation frames: their PNGs, the
    network input PyTorch made from them, its logits in f32 and f64)."""
    deterministic(0, args.threads)
    if model is None:
        model, _ = trained(args.model, args.out)
    info = read_json(os.path.join(args.out, f"{args.model}.train.json"))
    path = os.path.join(args.out, f"{args.model}.onnx")
    export(model, args.model, info["size"], path)
    items = read_json(os.path.join(args.data, "validation.json"))[:REFERENCE_FRAMES]
    ref = torch.stack([network_input(read_frame(item)[0], info["size"]) for item in items])
    with torch.no_grad():
        y32 = model(ref).numpy()
        y64 = model.double()(ref.double()).numpy()
        model.float()
    save_npy(os.path.join(args.out, f"{args.model}.reference.input.npy"), ref.numpy())
    save_npy(os.path.join(args.out, f"{args.model}.reference.output.npy"), y32.astype(np.float32))
    save_npy(os.path.join(args.out, f"{args.model}.reference.output_f64.npy"), y64)
    for i, item in enumerate(items):
        with open(item["image"], "rb") as f:
            blob = f.read()
        landing(os.path.join(args.out, f"{args.model}.reference.{i}.png"), lambda tmp: open(tmp, "wb").write(blob))
    print(f"{args.model}: exported {path}, |f32 - f64| max {np.abs(y32 - y64).max():.2e} on "
          f"{len(items)} reference frames")


def evaluate(args, model=None):
    deterministic(0, args.threads)
    if model is None:
        model, _ = trained(args.model, args.out)
    info = read_json(os.path.join(args.out, f"{args.model}.train.json"))
    train_set = load_split(args.data, "train", args.model, info["size"], flips=False)
    val = load_split(args.data, "validation", args.model, info["size"], flips=False)
    result = {"model": args.model, "trained": scores(confusion(val[1], predict(model, val[0]))),
              "mode_baseline": mode_baseline(train_set[1], val[1]), "untrained": info["untrained"],
              "train": {k: info[k] for k in ("size", "output", "steps", "batch", "frames", "train_seconds")}}
    write_text(os.path.join(args.out, f"{args.model}.eval.json"), json.dumps(result, indent=1))
    write_text(os.path.join(args.out, f"{args.model}.eval.md"), table(args.model, result))
    print(table(args.model, result))
    return result


def table(name, r):
    pct = lambda v: "-" if v is None else f"{100 * v:.1f}"  # noqa: E731
    head = "| | " + " | ".join(CLASSES) + " | mIoU | fw-IoU | pixel acc. |\n|" + " --- |" * (len(CLASSES) + 4) + "\n"
    rows = []
    for label, s in ((f"{name} (here)", r["trained"]), ("pixelwise mode (here)", r["mode_baseline"]),
                     (f"{name} untrained (here)", r["untrained"])):
        rows.append(f"| {label} | " + " | ".join(pct(s["iou"][c]) for c in CLASSES) +
                    f" | {pct(s['miou'])} | {pct(s['fwiou'])} | {pct(s['accuracy'])} |")
    t = THESIS[name]
    rows.append(f"| {name} (thesis, YCOR) | " + " | ".join(f"{v:.1f}" for v in t) + " | - |")
    tr = r["train"]
    return (f"{name}: validation IoU (%), input {tr['size']} -> output {tr['output']}, {tr['frames']['train']} "
            f"training frames, {tr['steps']} steps of {tr['batch']} ({tr['train_seconds']} s)\n\n" + head +
            "\n".join(rows) + f"\n\npixelwise-mode error rate: {1 - r['mode_baseline']['accuracy']:.2f} here, "
            f"{THESIS_MODE_ERROR} in the thesis (YCOR)\n")


# ---- check: what the CI-sized run must show ------------------------------------------------
def check(args):
    """Each trained model: onnx.checker, the metadata, the reference files' shapes, and that
    training learned: validation mIoU >= --min-miou and pixel accuracy >= --min-accuracy, and
    both above the pixelwise-mode baseline by --min-over-mode and the untrained network by --margin."""
    import onnx
    failed, seen = [], 0
    for name in MODELS:
        path = os.path.join(args.out, f"{name}.onnx")
        if not os.path.exists(path):
            continue
        seen += 1
        m = onnx.load(path)
        onnx.checker.check_model(m)
        props = {p.key: p.value for p in m.metadata_props}
        r = read_json(os.path.join(args.out, f"{name}.eval.json"))
        want = metadata(tuple(r_box for r_box in read_json(os.path.join(args.out, f"{name}.train.json"))["output_box"]))
        if props != want:
            failed.append(f"{name}: metadata {props} is not {want}")
        x = np.load(os.path.join(args.out, f"{name}.reference.input.npy"))
        y = np.load(os.path.join(args.out, f"{name}.reference.output.npy"))
        o = r["train"]["output"]
        if x.shape[1:] != (3, r["train"]["size"], r["train"]["size"]) or y.shape[1:] != (len(CLASSES), o, o):
            failed.append(f"{name}: reference shapes {x.shape} -> {y.shape}")
        t, b, u = r["trained"], r["mode_baseline"], r["untrained"]
        print(f"{name}: validation mIoU {t['miou']:.3f} (>= {args.min_miou}), accuracy {t['accuracy']:.3f} "
              f"(>= {args.min_accuracy}); pixelwise mode {b['miou']:.3f} / {b['accuracy']:.3f}, untrained "
              f"{u['miou']:.3f} / {u['accuracy']:.3f} (margins {args.min_over_mode} / {args.margin})")
        if not t["miou"] >= args.min_miou:
            failed.append(f"{name}: mIoU {t['miou']:.3f} < {args.min_miou}")
        if not t["accuracy"] >= args.min_accuracy:
            failed.append(f"{name}: pixel accuracy {t['accuracy']:.3f} < {args.min_accuracy}")
        for what, s, margin in (("the pixelwise mode", b, args.min_over_mode), ("the untrained network", u, args.margin)):
            for key in ("miou", "accuracy"):
                if not t[key] >= s[key] + margin:
                    failed.append(f"{name}: {key} {t[key]:.3f} not {margin} above {what}'s {s[key]:.3f}")
    if seen == 0:
        failed.append(f"no trained model in {args.out}")
    if failed:
        sys.exit("check: " + "; ".join(failed))
    print(f"check: {seen} models ok")


# ---- all ----------------------------------------------------------------------------------------
def run_all(args):
    p = PROFILES[args.profile]
    start = time.time()
    data_dir = os.path.join(args.out, "data")
    data(argparse.Namespace(umwelt=args.umwelt, out=data_dir, train_seeds=",".join(map(str, p["train_seeds"])),
                            validation_seeds=",".join(map(str, p["validation_seeds"])), frames=p["frames"],
                            every=p["every"], jobs=2, fresh=args.fresh))
    models = args.models.split(",") if args.models else list(p["models"])
    for name in models:
        if name not in p["models"]:
            sys.exit(f"trail_train: the {args.profile} profile has no {name} (it has {','.join(p['models'])})")
        q = p["models"][name]
        train(argparse.Namespace(data=data_dir, model=name, out=os.path.join(args.out, "models"), size=q["size"],
                                 steps=q["steps"], batch=q["batch"], seed=0, threads=args.threads))
    print(f"trail_train: all ({args.profile}) in {time.time() - start:.1f} s")


def parse_ints(text):
    return [int(v) for v in str(text).split(",") if v]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)

    d = sub.add_parser("data", help="simulate the seeds and list the frames")
    d.add_argument("--umwelt", required=True)
    d.add_argument("--out", required=True, help="data folder: sim/seedS/, train.json, validation.json")
    d.add_argument("--train-seeds", default="1,2,3,4")
    d.add_argument("--validation-seeds", default="101")
    d.add_argument("--frames", type=int, default=9, help="frames per seed (0.2 m apart)")
    d.add_argument("--every", type=int, default=2, help="keep every N-th frame")
    d.add_argument("--jobs", type=int, default=2)
    d.add_argument("--fresh", action="store_true")
    d.set_defaults(func=data)

    t = sub.add_parser("train", help="train, export ONNX with metadata, references, then eval")
    t.add_argument("--data", required=True)
    t.add_argument("--model", choices=MODELS, required=True)
    t.add_argument("--out", required=True, help="model folder")
    t.add_argument("--size", type=int, help="network input (default: 300 for darkfcn, 227 for cnnsfcn)")
    t.add_argument("--steps", type=int, default=150)
    t.add_argument("--batch", type=int, default=4)
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--threads", type=int, default=2, help="torch threads (fixed: part of determinism)")
    t.set_defaults(func=train)

    for cmd, func, what in (("export", export_cmd, "ONNX with metadata and the C++ test's references, from NAME.pt"),
                            ("eval", evaluate, "IoU table against the pixelwise mode and Table 5.4, from NAME.pt")):
        e = sub.add_parser(cmd, help=what)
        e.add_argument("--data", required=True)
        e.add_argument("--model", choices=MODELS, required=True)
        e.add_argument("--out", required=True, help="model folder written by train")
        e.add_argument("--threads", type=int, default=2)
        e.set_defaults(func=func)

    c = sub.add_parser("check", help="onnx.checker, metadata, and that training learned")
    c.add_argument("--out", required=True, help="model folder")
    c.add_argument("--min-miou", type=float, default=0.0)
    c.add_argument("--min-accuracy", type=float, default=0.0)
    c.add_argument("--margin", type=float, default=0.2, help="mIoU and accuracy above the untrained network's")
    c.add_argument("--min-over-mode", type=float, default=0.0, help="mIoU and accuracy above the pixelwise mode's")
    c.set_defaults(func=check)

    r = sub.add_parser("all", help="data, then train + export + eval each model of the profile")
    r.add_argument("--umwelt", required=True)
    r.add_argument("--out", required=True, help="folder: data/, models/")
    r.add_argument("--profile", choices=PROFILES, default="demo")
    r.add_argument("--models", help="a subset of the profile's models")
    r.add_argument("--threads", type=int, default=2)
    r.add_argument("--fresh", action="store_true", help="simulate even where the recordings exist")
    r.set_defaults(func=run_all)

    args = p.parse_args()
    if args.command == "train" and args.size is None:
        args.size = 300 if args.model == "darkfcn" else 227
    args.func(args)


if __name__ == "__main__":
    main()
