#!/usr/bin/python3
"""Trains VoxNet-LZ1, VoxNet-LZ2 and VoxNet as landing-zone detectors (thesis 4.4.1)
on `umwelt lz dataset` patches and exports them as ONNX for umwelt.

    /usr/bin/python3 tools/lz_train.py all --umwelt build/host/umwelt --out DIR [--profile ci|demo|full]
    /usr/bin/python3 tools/lz_train.py train --train DIR --validation DIR --out MODELDIR [--models lz2] ...
    /usr/bin/python3 tools/lz_train.py check --out MODELDIR [--min-auc 0.8]
    /usr/bin/python3 tools/lz_train.py ablate --train DIR --validation DIR [--models lz2] ...

Layouts of the dataset folders and of MODELDIR: docs/LZ.md ("Training"). Nothing written is
committed.
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import time

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import voxnet  # noqa: E402  (the network definitions, shared with the random-weight references)

MODELS = {"lz1": lambda: voxnet.voxnet_lz1(2), "lz2": lambda: voxnet.voxnet_lz2(2),
          "voxnet": lambda: voxnet.voxnet(classes=2)}  # VoxNet with a 2-class head for this task
OCCUPANCY = ("density", "logodds", "hit")
REFERENCE_PATCHES = 8  # validation patches of the C++ parity test
# Profiles of `all`: patches per set, models and epochs. `ci` must stay well under a
# minute on 2 cores; `demo` a couple of minutes; `full` is the thesis (six epochs).
# `full` is the thesis's training (4.4.1: SGD lr 0.01 momentum 0.9, six epochs). The short
# profiles train VoxNet (the cheapest of the three to train) with Adam (lr 1e-3): on a few
# hundred patches SGD at the thesis's settings barely leaves chance in the same steps
# (docs/LZ.md, "Training"), Adam learns the task.
PROFILES = {
    "ci": {"train": 240, "validation": 100, "models": "voxnet", "epochs": 10, "optimizer": "adam"},
    "demo": {"train": 600, "validation": 200, "models": "voxnet", "epochs": 10, "optimizer": "adam"},
    "full": {"train": 4000, "validation": 1000, "models": "lz1,lz2,voxnet", "epochs": 6, "optimizer": "sgd"},
}
LEARNING_RATE = {"sgd": 0.01, "adam": 0.001}


# ---- data ------------------------------------------------------------------------------
def load_set(folder, occupancy, limit=None):
    """(inputs [N, 1, 32, 32, 32] f32, labels [N] int64, patch indices [N]: the rows, as the score files want)."""
    path = os.path.join(folder, f"input_{occupancy}.npy")
    if not os.path.exists(path):
        sys.exit(f"lz_train: {path} does not exist (make it with `umwelt lz dataset --models {occupancy}`)")
    x = np.load(path, mmap_mode="r")
    y = np.load(os.path.join(folder, "labels.npy"))
    if x.ndim != 5 or x.shape[1:] != (1, voxnet.EDGE, voxnet.EDGE, voxnet.EDGE) or x.dtype != np.float32:
        sys.exit(f"lz_train: {path} is {x.dtype} {list(x.shape)}, not f32 [N, 1, 32, 32, 32]")
    if y.shape != (x.shape[0],):
        sys.exit(f"lz_train: {folder}/labels.npy has shape {list(y.shape)}, the inputs have {x.shape[0]} patches")
    n = x.shape[0] if limit is None else min(limit, x.shape[0])
    labels = y[:n].astype(np.int64)
    if not np.isin(labels, (0, 1)).all():
        sys.exit(f"lz_train: {folder}/labels.npy holds values other than 0 and 1")
    return np.array(x[:n]), labels, np.arange(n)  # a copy: torch wants writable arrays


def symmetry(x, s):
    """The grid's symmetry s of 0..7 about z (dims: N, C, z, y, x): s % 4 quarter turns, then a
    mirror in x when s >= 4. Exact on the voxel lattice, unlike an arbitrary yaw."""
    x = torch.rot90(x, s % 4, dims=(3, 4))
    return torch.flip(x, dims=(4,)) if s >= 4 else x


# ---- metrics ---------------------------------------------------------------------------
def auc(labels, scores):
    """Area under the ROC curve: the Mann-Whitney statistic P(score of a safe patch > score of
    an unsafe one), ties counted half."""
    labels = np.asarray(labels)
    scores = np.asarray(scores, np.float64)
    pos, neg = scores[labels == 1], scores[labels == 0]
    if len(pos) == 0 or len(neg) == 0:
        return float("nan")
    order = np.sort(neg)
    below = np.searchsorted(order, pos, side="left")
    ties = np.searchsorted(order, pos, side="right") - below
    return float((below + 0.5 * ties).sum() / (len(pos) * len(neg)))


def landing(path, write):
    """Every file all or nothing: `write(temporary path)` beside `path`, synced, then renamed over it."""
    tmp = f"{path}.tmp{os.getpid()}"
    try:
        write(tmp)
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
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


def write_scores(path, index, labels, scores):
    write_text(path, "index,label,score\n" + "".join(f"{int(i)},{int(y)},{float(s):.9g}\n"
                                                      for i, y, s in zip(index, labels, scores)))


# ---- training --------------------------------------------------------------------------
def build(name, seed):
    """A fresh network from `seed`: Glorot-uniform weights and zero biases. (He init, as
    tools/voxnet.py uses for its references, makes SGD at lr 0.01 / momentum 0.9 diverge on
    these inputs within the first epoch.)"""
    torch.manual_seed(seed)
    model = MODELS[name]()
    for m in model:
        if isinstance(m, (nn.Conv3d, nn.Linear)):
            nn.init.xavier_uniform_(m.weight)
            nn.init.zeros_(m.bias)
    return model


def logits(model, x):
    return model[:-1](x)  # the Sequential without its final Softmax


def rotated_probabilities(model, x, turns=4, batch=50):
    """Class probabilities [turns, N, 2] in eval mode of the patches turned by 0..turns-1
    quarter turns about z."""
    model.eval()
    out = []
    with torch.no_grad():
        for i in range(0, len(x), batch):
            xb = torch.from_numpy(x[i:i + batch])
            out.append(torch.stack([model(symmetry(xb, k)) for k in range(turns)]))
    return torch.cat(out, dim=1).numpy()


def safety(model, x):
    """(score with voting: the mean class-1 probability over the 4 rotations, score without)."""
    p = rotated_probabilities(model, x)[:, :, 1]
    return p.mean(axis=0), p[0]


def fit(model, x, y, epochs, batch, lr, momentum, augment, seed, log=print, optimizer="sgd"):
    """SGD with momentum (or Adam) on the NLL of the log-softmax, minibatches of `batch` in
    an order shuffled per epoch; with `augment`, each patch turned by one of the 8
    symmetries at random. Returns the mean loss of the last epoch."""
    rng = np.random.default_rng(seed)
    if optimizer == "adam":
        opt = torch.optim.Adam(model.parameters(), lr=lr)
    else:
        opt = torch.optim.SGD(model.parameters(), lr=lr, momentum=momentum)
    last = float("nan")
    for epoch in range(epochs):
        model.train()
        order = rng.permutation(len(x))
        total, seen = 0.0, 0
        for i in range(0, len(x), batch):
            pick = np.sort(order[i:i + batch])
            xb = torch.from_numpy(x[pick])
            if augment:
                sym = rng.integers(0, 8, len(pick))
                xb = torch.stack([symmetry(xb[j:j + 1], int(s))[0] for j, s in enumerate(sym)])
            yb = torch.from_numpy(y[pick])
            loss = F.nll_loss(F.log_softmax(logits(model, xb), dim=1), yb)
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss) * len(pick)
            seen += len(pick)
        last = total / seen
        log(f"  epoch {epoch + 1}/{epochs}: mean training loss {last:.4f}")
    return last


def export(model, path):
    """ONNX opset 13, input `input` [N, 1, 32, 32, 32] (N dynamic), output `probabilities` [N, 2]."""
    model.eval()
    x = torch.zeros(1, 1, voxnet.EDGE, voxnet.EDGE, voxnet.EDGE)
    landing(path, lambda tmp: torch.onnx.export(
        model, x, tmp, opset_version=13, input_names=["input"], output_names=["probabilities"],
        dynamic_axes={"input": {0: "N"}, "probabilities": {0: "N"}}, do_constant_folding=True))


def deterministic(seed, threads):
    torch.manual_seed(seed)
    torch.set_num_threads(threads)
    torch.use_deterministic_algorithms(True)


def train(args):
    models = parse_models(args.models)
    deterministic(args.seed, args.threads)
    x, y, _ = load_set(args.train, args.occupancy, args.limit)
    vx, vy, vindex = load_set(args.validation, args.occupancy, args.limit)
    os.makedirs(args.out, exist_ok=True)
    metrics_path = os.path.join(args.out, "metrics.json")
    metrics = {}
    if os.path.exists(metrics_path):
        with open(metrics_path) as f:
            metrics = json.load(f)  # keep the other models' entries of an earlier run
    print(f"lz_train: {len(x)} training patches ({int(y.sum())} safe), {len(vx)} validation ({int(vy.sum())} safe), "
          f"{args.occupancy} input, {args.threads} threads")
    for i, name in enumerate(models):
        start = time.time()
        lr = args.lr if args.lr is not None else LEARNING_RATE[args.optimizer]
        how = f"SGD lr {lr} momentum {args.momentum}" if args.optimizer == "sgd" else f"Adam lr {lr}"
        print(f"{name}: {args.epochs} epochs, minibatch {args.batch}, {how}, "
              f"augmentation {'off' if args.no_augment else 'on'}")
        model = build(name, args.seed + i)
        loss = fit(model, x, y, args.epochs, args.batch, lr, args.momentum, not args.no_augment, args.seed + i,
                   optimizer=args.optimizer)
        voted, single = safety(model, vx)
        export(model, os.path.join(args.out, f"{name}.onnx"))
        write_scores(os.path.join(args.out, f"{name}.scores.csv"), vindex, vy, voted)
        write_scores(os.path.join(args.out, f"{name}-novote.scores.csv"), vindex, vy, single)
        ref = vx[:REFERENCE_PATCHES]
        save_npy(os.path.join(args.out, f"{name}.reference.input.npy"), ref)
        save_npy(os.path.join(args.out, f"{name}.reference.output.npy"),
                rotated_probabilities(model, ref, turns=1)[0].astype(np.float32))
        entry = {"auc": auc(vy, voted), "auc_novote": auc(vy, single),
                 "accuracy": float(((voted > 0.5) == (vy == 1)).mean()), "final_training_loss": loss,
                 "seconds": round(time.time() - start, 1), "epochs": args.epochs,
                 "patches": {"train": int(len(x)), "validation": int(len(vx))},
                 "arguments": {k: v for k, v in vars(args).items() if k != "func"}}
        metrics[name] = entry
        write_text(metrics_path, json.dumps(metrics, indent=1))
        print(f"{name}: validation AUC {entry['auc']:.4f} (with voting), {entry['auc_novote']:.4f} (without), "
              f"accuracy {entry['accuracy']:.3f} at 0.5, {entry['seconds']} s -> {args.out}/{name}.onnx")
    return metrics


# ---- check: what the CI-sized run must show ------------------------------------------------
def check(args):
    """The models' ONNX files pass onnx.checker, take [N, 1, 32, 32, 32] and compute, run by
    voxnet.py's NumPy interpreter in f64, the reference probabilities PyTorch wrote; with
    --min-auc, each model's validation AUC (with voting) reaches it."""
    import onnx
    with open(os.path.join(args.out, "metrics.json")) as f:
        metrics = json.load(f)
    failed = []
    for name, m in metrics.items():
        model = onnx.load(os.path.join(args.out, f"{name}.onnx"))
        onnx.checker.check_model(model, full_check=True)
        dims = [d.dim_param or d.dim_value for d in model.graph.input[0].type.tensor_type.shape.dim]
        x = np.load(os.path.join(args.out, f"{name}.reference.input.npy"))[:2]
        want = np.load(os.path.join(args.out, f"{name}.reference.output.npy"))[:2]
        err = float(np.abs(voxnet.run_onnx(model, x) - want).max())
        required = "" if args.min_auc is None else f" (>= {args.min_auc} required)"
        print(f"{name}: onnx.checker ok, input {model.graph.input[0].name} {dims}; "
              f"max |onnx(NumPy f64) - PyTorch f32| = {err:.2e}; validation AUC {m['auc']:.4f}{required}, "
              f"without voting {m['auc_novote']:.4f}")
        # f32 against f64 on the same weights: ~1e-6 at most; a wrong export is off by >> 1e-3.
        if dims != ["N", 1, 32, 32, 32] or not err <= 1e-4:
            failed.append(f"{name}: the exported ONNX model is not the trained one")
        for suffix in ("", "-novote"):
            with open(os.path.join(args.out, f"{name}{suffix}.scores.csv")) as f:
                rows = list(csv.DictReader(f))
            scores = np.array([float(r["score"]) for r in rows])
            if len(rows) != m["patches"]["validation"] or not ((scores >= 0) & (scores <= 1)).all() or \
                    {r["label"] for r in rows} - {"0", "1"}:
                failed.append(f"{name}{suffix}.scores.csv: not {m['patches']['validation']} rows of labels 0/1 "
                              "and scores in [0, 1]")
            if suffix and not np.abs(scores[:len(want)] - want[:, 1]).max() <= 1e-6:
                failed.append(f"{name}-novote.scores.csv does not start with the reference patches' scores")
        if not 0 <= m["auc"] <= 1 or not 0 <= m["auc_novote"] <= 1:
            failed.append(f"{name}: validation AUC {m['auc']} is not a number in [0, 1]")
        elif args.min_auc is not None and not m["auc"] >= args.min_auc:
            failed.append(f"{name}: validation AUC {m['auc']:.4f} < {args.min_auc}")
    if failed:
        sys.exit("check: " + "; ".join(failed))
    print(f"check: {len(metrics)} models ok")


# ---- ablations (thesis Tables 4.4a and 4.4b) -------------------------------------------------
def ablate(args):
    models = parse_models(args.models)
    deterministic(args.seed, args.threads)
    lr = args.lr if args.lr is not None else LEARNING_RATE[args.optimizer]
    rows_a, rows_b = [], []
    for i, name in enumerate(models):
        x, y, _ = load_set(args.train, "density", args.limit)
        vx, vy, _ = load_set(args.validation, "density", args.limit)
        cells = {}
        for augment in (False, True):
            model = build(name, args.seed + i)
            fit(model, x, y, args.epochs, args.batch, lr, args.momentum, augment, args.seed + i, optimizer=args.optimizer)
            voted, single = safety(model, vx)
            cells[augment, False], cells[augment, True] = auc(vy, single), auc(vy, voted)
            if augment:
                density = cells[True, True]
        rows_a.append(f"| {name} | {cells[False, False]:.3f} | {cells[False, True]:.3f} | "
                      f"{cells[True, False]:.3f} | {cells[True, True]:.3f} |")
        by_model = {"density": density}
        for occupancy in ("logodds", "hit"):
            x, y, _ = load_set(args.train, occupancy, args.limit)
            vx, vy, _ = load_set(args.validation, occupancy, args.limit)
            model = build(name, args.seed + i)
            fit(model, x, y, args.epochs, args.batch, lr, args.momentum, True, args.seed + i, optimizer=args.optimizer)
            by_model[occupancy] = auc(vy, safety(model, vx)[0])
        rows_b.append(f"| {name} | {by_model['density']:.3f} | {by_model['logodds']:.3f} | {by_model['hit']:.3f} |")
    print(f"\nTable 4.4a: validation AUC, rotation augmentation at training x voting at test "
          f"({len(x)} training / {len(vx)} validation patches, {args.epochs} epochs, density input)\n")
    print("| model | no augmentation, no voting | no augmentation, voting | augmentation, no voting | "
          "augmentation, voting |\n| --- | --- | --- | --- | --- |")
    print("\n".join(rows_a))
    print("\nTable 4.4b: validation AUC by occupancy model (augmentation and voting)\n")
    print("| model | density | binary log-odds | hit grid |\n| --- | --- | --- | --- |")
    print("\n".join(rows_b))


# ---- all: datasets from the default seeds, then training -------------------------------------
def dataset(umwelt, folder, patches, seed, split, occupancy, fresh):
    """Runs `umwelt lz dataset` unless `folder` already holds that dataset (a cache) and not `fresh`."""
    manifest = os.path.join(folder, "manifest.json")
    if os.path.exists(manifest) and not fresh:
        with open(manifest) as f:
            m = json.load(f)
        if (m.get("patches"), m.get("seed"), m.get("split")) == (patches, seed, split) and \
                set(occupancy) <= set(m.get("models", [])):
            print(f"lz_train: reusing {folder} ({patches} {split} patches, seed {seed})")
            return
    cmd = [umwelt, "lz", "dataset", "--out", folder, "--patches", str(patches), "--seed", str(seed),
           "--split", split, "--models", ",".join(occupancy)]
    print("lz_train: " + " ".join(cmd), flush=True)
    start = time.time()
    subprocess.run(cmd, check=True)
    print(f"lz_train: {split} set in {time.time() - start:.1f} s", flush=True)


def run_all(args):
    p = PROFILES[args.profile]
    start = time.time()
    occupancy = list(OCCUPANCY) if args.ablate else ["density"]
    train_dir, val_dir = os.path.join(args.out, "train"), os.path.join(args.out, "validation")
    dataset(args.umwelt, train_dir, p["train"], 1, "train", occupancy, args.fresh)
    dataset(args.umwelt, val_dir, p["validation"], 2, "validation", occupancy, args.fresh)
    common = dict(train=train_dir, validation=val_dir, epochs=p["epochs"], batch=20, lr=None, momentum=0.9,
                  seed=0, limit=None, threads=args.threads, models=p["models"],
                  optimizer=args.optimizer or p["optimizer"])
    train(argparse.Namespace(**common, out=os.path.join(args.out, "models"), occupancy="density",
                             no_augment=False, profile=args.profile))
    if args.ablate:
        ablate(argparse.Namespace(**common))
    print(f"lz_train: all ({args.profile}) in {time.time() - start:.1f} s")


def parse_models(text):
    models = [m for m in text.split(",") if m]
    for m in models:
        if m not in MODELS:
            sys.exit(f"lz_train: unknown model {m} (one of {','.join(MODELS)})")
    return models


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)

    def hyper(q, models):
        q.add_argument("--train", required=True, help="training set folder (umwelt lz dataset --split train)")
        q.add_argument("--validation", required=True, help="validation set folder (--split validation)")
        q.add_argument("--models", default=models, help="comma separated subset of " + ",".join(MODELS))
        q.add_argument("--epochs", type=int, default=6)
        q.add_argument("--batch", type=int, default=20, help="minibatch size")
        q.add_argument("--optimizer", choices=sorted(LEARNING_RATE), default="sgd",
                       help="sgd: the thesis's (momentum below); adam: what the short profiles use")
        q.add_argument("--lr", type=float, help="learning rate (default: sgd 0.01, adam 0.001)")
        q.add_argument("--momentum", type=float, default=0.9)
        q.add_argument("--seed", type=int, default=0, help="weights, order and augmentation of model i use seed + i")
        q.add_argument("--limit", type=int, help="use at most the first N patches of each set")
        q.add_argument("--threads", type=int, default=2, help="torch threads (fixed: part of determinism)")

    t = sub.add_parser("train", help="train, export ONNX, write scores and metrics")
    hyper(t, "lz1,lz2,voxnet")
    t.add_argument("--out", required=True, help="model folder")
    t.add_argument("--occupancy", choices=OCCUPANCY, default="density", help="which input_<model>.npy")
    t.add_argument("--no-augment", action="store_true", help="no rotation augmentation at training")
    t.set_defaults(func=train)

    a = sub.add_parser("ablate", help="Tables 4.4a (augmentation x voting) and 4.4b (occupancy model)")
    hyper(a, "lz2")
    a.set_defaults(func=ablate)

    c = sub.add_parser("check", help="onnx.checker, export parity and a minimum validation AUC")
    c.add_argument("--out", required=True, help="model folder written by train")
    c.add_argument("--min-auc", type=float, help="the least validation AUC (with voting) each model must reach")
    c.set_defaults(func=check)

    r = sub.add_parser("all", help="umwelt lz dataset for both sets from the default seeds, then train")
    r.add_argument("--umwelt", required=True, help="the umwelt command line tool")
    r.add_argument("--out", required=True, help="folder: train/, validation/, models/")
    r.add_argument("--profile", choices=PROFILES, default="demo",
                   help=", ".join(f"{k}: {v['train']}/{v['validation']} patches, {v['models']}, {v['epochs']} epochs, "
                                  f"{v['optimizer']}" for k, v in PROFILES.items()))
    r.add_argument("--threads", type=int, default=2)
    r.add_argument("--fresh", action="store_true", help="make the datasets even where they exist")
    r.add_argument("--optimizer", choices=sorted(LEARNING_RATE), help="instead of the profile's")
    r.add_argument("--ablate", action="store_true", help="also the ablations (all three occupancy models)")
    r.set_defaults(func=run_all)

    args = p.parse_args()
    args.func(args)


if __name__ == "__main__":
    main()
