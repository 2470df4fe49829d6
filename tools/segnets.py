#!/usr/bin/python3
"""The thesis's 2D segmentation networks in PyTorch with seeded random weights: ENet
(ch. 5.2.2, Paszke et al. 2016), dark-fcn and cnns-fcn (ch. 5.3.2, Figure 5.15) and
ScoutNet (ch. 6.3.1); ONNX export and reference inputs/outputs for umwelt's tests.

    /usr/bin/python3 tools/segnets.py generate --out build/segnets [--models enet,darkfcn]
    /usr/bin/python3 tools/segnets.py export   --out DIR [--opset 13]
    /usr/bin/python3 tools/segnets.py refs     --out DIR

Every model maps a normalised RGB image [N, 3, H, W] to class logits [N, K, h, w]
(`input` -> `logits`). Where Figure 5.15 and the text disagree, or the text leaves a
choice, the choice is stated at the model (docs/SEGMENTATION.md collects them).
Everything written is generated; never commit it.
"""
import argparse
import json
import os

import numpy as np
import onnx
import torch
import torch.nn.functional as F
from torch import nn

SEED = 2017  # weights of model m use SEED + index of m in MODELS


# ---- building blocks ----------------------------------------------------------------
def fuse(up, skip):
    """FCN's `fuse`: an elementwise sum of an upsampled map and a skip layer. Where the
    two differ in size (strides that do not invert each other exactly), the larger is
    cut to the smaller from the top-left corner, as Caffe's Crop with offset 0."""
    h, w = min(up.shape[2], skip.shape[2]), min(up.shape[3], skip.shape[3])
    if up.shape[2:] != (h, w):
        up = up[:, :, :h, :w]
    if skip.shape[2:] != (h, w):
        skip = skip[:, :, :h, :w]
    return up + skip


class ConvBnAct(nn.Sequential):
    """Convolution, batch norm, activation (Darknet's leaky ReLU 0.1 by default)."""

    def __init__(self, c_in, c_out, k, stride=1, pad=None, act="leaky"):
        pad = k // 2 if pad is None else pad
        layers = [nn.Conv2d(c_in, c_out, k, stride, pad, bias=False), nn.BatchNorm2d(c_out)]
        layers.append(nn.LeakyReLU(0.1) if act == "leaky" else nn.ReLU())
        super().__init__(*layers)


# ---- dark-fcn (Figure 5.15, right) ---------------------------------------------------
class DarkFcn(nn.Module):
    """Darknet convolutionalised (conv01-conv18, 3x3 and 1x1, max pools 2/2 in Caffe's
    ceil mode) with the skip layers pool04nin, pool03nin, pool02nin and four transposed
    convolutions. Figure 5.15 lists up4 as kernel 4 stride 2, which would end at half
    the input; the text says 300 -> 300, so up4 here upsamples by 4 (kernel 8, stride 4,
    padding 2). fuse1 cuts up1 (20x20 at a 300 input) to pool04's 19x19."""

    def __init__(self, classes=8):
        super().__init__()
        spec = [(32, 3), "P", (64, 3), "P", (128, 3), (64, 1), (128, 3), "P", (256, 3), (128, 1), (256, 3), "P",
                (512, 3), (256, 1), (512, 3), (256, 1), (512, 3), "P", (1024, 3), (512, 1), (1024, 3), (512, 1),
                (1024, 3)]
        self.stages = nn.ModuleList([nn.Sequential()])
        c = 3
        for s in spec:
            if s == "P":
                self.stages.append(nn.Sequential())
                continue
            self.stages[-1].append(ConvBnAct(c, s[0], s[1]))
            c = s[0]
        self.pool = nn.MaxPool2d(2, 2, ceil_mode=True)
        self.conv18nin = nn.Conv2d(1024, 64, 1)
        self.pool04nin, self.pool03nin, self.pool02nin = (nn.Conv2d(c, 64, 1) for c in (256, 128, 64))
        self.up1, self.up2, self.up3 = (nn.ConvTranspose2d(64, 64, 4, 2, 1) for _ in range(3))
        self.up4 = nn.ConvTranspose2d(64, 64, 8, 4, 2)
        self.up4nin = nn.Conv2d(64, classes, 1)

    def forward(self, x):
        pools = []
        for i, stage in enumerate(self.stages):
            x = stage(x)
            if i + 1 < len(self.stages):
                x = self.pool(x)
                pools.append(x)  # pool01 .. pool05
        x = self.conv18nin(x)
        x = fuse(self.up1(x), self.pool04nin(pools[3]))
        x = fuse(self.up2(x), self.pool03nin(pools[2]))
        x = fuse(self.up3(x), self.pool02nin(pools[1]))
        return self.up4nin(self.up4(x))


# ---- cnns-fcn (Figure 5.15, left) ----------------------------------------------------
class _Lrn(torch.autograd.Function):
    """Local response normalisation exported as ONNX's LRN (tracing F.local_response_norm
    would record its decomposition: pads, an average pool, reshapes)."""

    @staticmethod
    def forward(ctx, x, size, alpha, beta, k):
        return F.local_response_norm(x, size, alpha, beta, k)

    @staticmethod
    def symbolic(g, x, size, alpha, beta, k):
        return g.op("LRN", x, size_i=size, alpha_f=alpha, beta_f=beta, bias_f=k)


class Lrn(nn.Module):
    def __init__(self, size, alpha, beta, k):
        super().__init__()
        self.args = (size, alpha, beta, k)

    def forward(self, x):
        return _Lrn.apply(x, *self.args)



class CnnsFcn(nn.Module):
    """VGG-CNN-S convolutionalised (Chatfield et al.): conv1 7/2, LRN, pool1 2/2, conv2 5,
    pool2 2/2, conv3-5 3, pool5 3/3, convfc6 6x6 x 4096, convfc7 1x1 x 4096, ninfc7, and
    the skips conv5nin, pool1nin, conv1nin summed after up1 (4/2), up2 (4/2), up3 (5/3).
    227 -> 109: conv2 pads 2, conv3-5 pad 1, convfc6 keeps pool5's 9 x 9 (padding 2
    before and 3 after), up1/up2 pad 1, up3 pads 1 with output padding 1; each fuse cuts
    the larger map to the smaller (Caffe's Crop)."""

    def __init__(self, classes=8):
        super().__init__()
        self.conv1 = nn.Sequential(nn.Conv2d(3, 96, 7, 2), nn.ReLU())
        self.norm1 = Lrn(5, 5e-4, 0.75, 2.0)
        self.pool1 = nn.MaxPool2d(2, 2)
        self.conv2 = nn.Sequential(nn.Conv2d(96, 256, 5, 1, 2), nn.ReLU(), nn.MaxPool2d(2, 2))
        self.conv3_5 = nn.Sequential(*[m for c in (256, 512, 512) for m in (nn.Conv2d(c, 512, 3, 1, 1), nn.ReLU())])
        self.pool5 = nn.MaxPool2d(3, 3)
        self.fc = nn.Sequential(nn.ZeroPad2d((2, 3, 2, 3)), nn.Conv2d(512, 4096, 6), nn.ReLU(), nn.Conv2d(4096, 4096, 1), nn.ReLU(),
                                nn.Conv2d(4096, classes, 1))
        self.conv5nin, self.pool1nin, self.conv1nin = (nn.Conv2d(c, classes, 1) for c in (512, 96, 96))
        self.up1, self.up2 = (nn.ConvTranspose2d(classes, classes, 4, 2, 1) for _ in range(2))
        self.up3 = nn.ConvTranspose2d(classes, classes, 5, 3, 1, output_padding=1)

    def forward(self, x):
        conv1 = self.conv1(x)
        pool1 = self.pool1(self.norm1(conv1))
        conv5 = self.conv3_5(self.conv2(pool1))
        x = self.fc(self.pool5(conv5))
        x = fuse(self.up1(x), self.conv5nin(conv5))
        x = fuse(self.up2(x), self.pool1nin(pool1))
        return fuse(self.up3(x), self.conv1nin(conv1))


# ---- ScoutNet (ch. 6.3.1; its figure is missing from the text) ----------------------
class ScoutNet(nn.Module):
    """Designed from the text: 448 -> 28 (stride 16); few filters in the first layers
    (Tiny-YOLO's 16-32-64-128); no input padding (conv1 and conv2, at the two largest
    resolutions, are unpadded: 448 -> 446 -> 223 -> 221 -> 110; later layers pad);
    skip layers (pool3 and conv6 scored by 1x1 convolutions and summed); a fully
    connected layer with global information (global average of conv7 -> FC 256 -> 64,
    added to every position's score through a 1x1 projection); ReLU; two classes, as
    the thesis labels cars only."""

    def __init__(self, classes=2):
        super().__init__()
        self.conv1 = nn.Sequential(ConvBnAct(3, 16, 3, pad=0), nn.MaxPool2d(2, 2))           # 446 -> 223
        self.conv2 = nn.Sequential(ConvBnAct(16, 32, 3, pad=0), nn.MaxPool2d(2, 2))          # 221 -> 110
        self.conv3 = nn.Sequential(ConvBnAct(32, 64, 3), nn.MaxPool2d(2, 2))                 # 110 -> 55
        self.conv4 = nn.Sequential(ConvBnAct(64, 128, 3), nn.MaxPool2d(2, 2, ceil_mode=True))  # 55 -> 28
        self.conv5_7 = nn.Sequential(ConvBnAct(128, 256, 3), ConvBnAct(256, 128, 1), ConvBnAct(128, 256, 3))
        self.global_fc = nn.Sequential(nn.Linear(256, 64), nn.ReLU())
        self.score = nn.Conv2d(256, classes, 1)
        self.score_global = nn.Conv2d(64, classes, 1)
        self.score_pool3 = nn.Sequential(nn.Conv2d(64, classes, 1), nn.MaxPool2d(2, 2, ceil_mode=True))

    def forward(self, x):
        pool3 = self.conv3(self.conv2(self.conv1(x)))
        x = self.conv5_7(self.conv4(pool3))
        g = self.global_fc(F.adaptive_avg_pool2d(x, 1).flatten(1))
        g = self.score_global(g.reshape(g.shape[0], -1, 1, 1))
        return self.score(x) + g + self.score_pool3(pool3)


# ---- ENet (Paszke et al. 2016; thesis Figure 5.7) ------------------------------------
class Initial(nn.Module):
    """3x3 stride-2 convolution (13 filters) concatenated with a 2x2 max pool of the input."""

    def __init__(self):
        super().__init__()
        self.conv = nn.Conv2d(3, 13, 3, 2, 1, bias=False)
        self.bn = nn.BatchNorm2d(16)
        self.act = nn.PReLU(16)

    def forward(self, x):
        return self.act(self.bn(torch.cat([self.conv(x), F.max_pool2d(x, 2, 2)], 1)))


class Bottleneck(nn.Module):
    """ENet's bottleneck: 1x1 (or 2x2 stride 2 when downsampling) projection to a
    quarter of the channels, a regular / dilated / asymmetric 5 (5x1 then 1x5) /
    transposed 3x3 stride-2 convolution, a 1x1 expansion, spatial dropout (identity at
    inference), and PReLU(main + skip). The skip is the input, max pooled with its
    indices and zero-padded in channels when downsampling, or a 1x1 convolution then a
    max unpooling with the matching indices when upsampling."""

    def __init__(self, c_in, c_out, kind="regular", dilation=1, dropout=0.1):
        super().__init__()
        inner = c_in // 4
        self.kind = kind
        first = nn.Conv2d(c_in, inner, 2, 2, bias=False) if kind == "down" else nn.Conv2d(c_in, inner, 1, bias=False)
        if kind == "asymmetric":
            middle = [nn.Conv2d(inner, inner, (5, 1), padding=(2, 0), bias=False),
                      nn.Conv2d(inner, inner, (1, 5), padding=(0, 2), bias=False)]
        elif kind == "up":
            middle = [nn.ConvTranspose2d(inner, inner, 3, 2, 1, output_padding=1, bias=False)]
        else:
            middle = [nn.Conv2d(inner, inner, 3, padding=dilation, dilation=dilation, bias=False)]
        self.main = nn.Sequential(first, nn.BatchNorm2d(inner), nn.PReLU(inner), *middle, nn.BatchNorm2d(inner),
                                  nn.PReLU(inner), nn.Conv2d(inner, c_out, 1, bias=False), nn.BatchNorm2d(c_out),
                                  nn.Dropout2d(dropout))
        if kind == "up":
            self.skip = nn.Sequential(nn.Conv2d(c_in, c_out, 1, bias=False), nn.BatchNorm2d(c_out))
        self.pad = c_out - c_in
        self.act = nn.PReLU(c_out)

    def forward(self, x, indices=None):
        if self.kind == "down":
            skip, indices = F.max_pool2d(x, 2, 2, return_indices=True)
            skip = F.pad(skip, (0, 0, 0, 0, 0, self.pad))
            return self.act(self.main(x) + skip), indices
        if self.kind == "up":
            skip = F.max_unpool2d(self.skip(x), indices, 2, 2, output_size=[2 * x.shape[2], 2 * x.shape[3]])
            return self.act(self.main(x) + skip)
        return self.act(self.main(x) + x)


class ENet(nn.Module):
    def __init__(self, classes=4):
        super().__init__()
        self.initial = Initial()
        self.down1 = Bottleneck(16, 64, "down", dropout=0.01)
        self.stage1 = nn.Sequential(*[Bottleneck(64, 64, dropout=0.01) for _ in range(4)])
        self.down2 = Bottleneck(64, 128, "down")
        stage = [("regular", 1), ("dilated", 2), ("asymmetric", 1), ("dilated", 4), ("regular", 1), ("dilated", 8),
                 ("asymmetric", 1), ("dilated", 16)]
        self.stage2 = nn.Sequential(*[Bottleneck(128, 128, k, d) for k, d in stage])
        self.stage3 = nn.Sequential(*[Bottleneck(128, 128, k, d) for k, d in stage])
        self.up4 = Bottleneck(128, 64, "up")
        self.stage4 = nn.Sequential(Bottleneck(64, 64), Bottleneck(64, 64))
        self.up5 = Bottleneck(64, 16, "up")
        self.stage5 = Bottleneck(16, 16)
        self.full = nn.ConvTranspose2d(16, classes, 2, 2)

    def forward(self, x):
        x = self.initial(x)
        x, i1 = self.down1(x)
        x, i2 = self.down2(self.stage1(x))
        x = self.stage3(self.stage2(x))
        x = self.stage4(self.up4(x, i2))
        x = self.stage5(self.up5(x, i1))
        return self.full(x)


# name: (constructor, input height, width, batch of the reference)
MODELS = {
    "enet": (ENet, 512, 512, 1),
    "enet360": (ENet, 360, 480, 1),
    "darkfcn": (DarkFcn, 300, 300, 1),
    "darkfcn448": (DarkFcn, 448, 448, 1),
    "cnnsfcn": (CnnsFcn, 227, 227, 1),
    "scoutnet": (ScoutNet, 448, 448, 4),  # four 448 x 448 patches of an 896 x 896 centre crop
}


TRAIL = "smooth_trail,grass,rough_trail,puddle,obstacle,low_vegetation,high_vegetation,sky"  # Table 5.4
LABELS = {"enet": "high_vegetation,rough_terrain,smooth_terrain,no_info",  # ch. 5.2's four classes
          "darkfcn": TRAIL, "darkfcn448": TRAIL, "cnnsfcn": TRAIL, "scoutnet": "background,car"}  # ch. 6: cars
LABELS["enet360"] = LABELS["enet"]


def build(name):
    """The model in eval mode with seeded random weights: He-initialised convolutions,
    batch norms with random statistics and affine terms (so folding them is tested), and
    PReLU slopes spread over [0, 0.5]."""
    torch.manual_seed(SEED + list(MODELS).index(name))
    model = MODELS[name][0]().eval()
    for m in model.modules():
        if isinstance(m, (nn.Conv2d, nn.ConvTranspose2d, nn.Linear)):
            nn.init.kaiming_normal_(m.weight, a=0.1)
            if m.bias is not None:
                nn.init.uniform_(m.bias, -0.1, 0.1)
        elif isinstance(m, nn.BatchNorm2d):
            nn.init.uniform_(m.weight, 0.5, 1.5)
            nn.init.uniform_(m.bias, -0.2, 0.2)
            m.running_mean.uniform_(-0.2, 0.2)
            m.running_var.uniform_(0.5, 2.0)
        elif isinstance(m, nn.PReLU):
            nn.init.uniform_(m.weight, 0.0, 0.5)
    # ENet's residual sums would grow the activations by ~sqrt(2) per bottleneck
    # (to ~1e4 at the output): a small scale on each branch's last batch norm keeps
    # them at a few units, as a trained network's are.
    for m in model.modules():
        if isinstance(m, Bottleneck):
            m.main[-2].weight.data *= 0.25
    return model


def images(name, seed):
    """A batch of camera-like inputs, normalised: smooth colour gradients, a few
    rectangles and noise, about zero mean and unit variance per channel, quantised."""
    _, h, w, batch = MODELS[name]
    rng = np.random.default_rng(seed)
    y, x = np.meshgrid(np.linspace(0, 1, h), np.linspace(0, 1, w), indexing="ij")
    out = np.empty((batch, 3, h, w), np.float32)
    for n in range(batch):
        for c in range(3):
            a = rng.uniform(-1, 1, 3)
            img = a[0] * x + a[1] * y + a[2] * np.sin(6 * x + 4 * y + rng.uniform(0, 6))
            for _ in range(4):
                y0, x0 = rng.integers(0, h - 8), rng.integers(0, w - 8)
                img[y0:y0 + rng.integers(4, h // 3), x0:x0 + rng.integers(4, w // 3)] += rng.uniform(-1, 1)
            img += rng.normal(0, 0.1, img.shape)
            out[n, c] = (img - img.mean()) / (img.std() + 1e-6)
    # Quantised like an 8-bit camera's pixels (steps of 1/64): equal pixels tie exactly,
    # distinct ones differ far beyond rounding, so the first max pools pick one element.
    return np.round(out * 64) / 64


# ---- export ---------------------------------------------------------------------------
# PyTorch's pooling indices count within each (n, c) plane; ONNX's MaxPool Indices and
# MaxUnpool count over the whole tensor. Torch 1.13 exports max_pool2d_with_indices as
# a MaxPool plus index arithmetic (a second MaxPool and a Sub) and cannot export
# max_unpool2d at all. Both symbolics below emit the plain ONNX ops instead: MaxPool's
# second output and MaxUnpool use the flat indices of the ONNX convention throughout, so
# the exported graph needs no integer arithmetic and computes what the eager model does.
def _register_symbolics(opset):
    from torch.onnx import register_custom_op_symbolic
    from torch.onnx import symbolic_helper as sym

    def max_pool2d_with_indices(g, x, kernel, stride, padding, dilation, ceil_mode):
        kernel = sym._maybe_get_const(kernel, "is")
        stride = sym._maybe_get_const(stride, "is") or kernel
        padding = sym._maybe_get_const(padding, "is")
        dilation = sym._maybe_get_const(dilation, "is")
        ceil = sym._maybe_get_const(ceil_mode, "i")
        attrs = dict(kernel_shape_i=kernel, strides_i=stride, pads_i=list(padding) * 2, ceil_mode_i=ceil)
        if any(d != 1 for d in dilation):
            attrs["dilations_i"] = dilation
        return g.op("MaxPool", x, outputs=2, **attrs)

    def max_unpool2d(g, x, indices, output_size):
        # aten::max_unpool2d carries no kernel, only the output size (traced from
        # shapes here, so not a constant): this symbolic is for ENet's 2 x 2 stride-2
        # unpooling of even-sized maps, whose output is ONNX's default (2 x the input).
        return g.op("MaxUnpool", x, indices, kernel_shape_i=[2, 2], strides_i=[2, 2])

    register_custom_op_symbolic("aten::max_pool2d_with_indices", max_pool2d_with_indices, opset)
    register_custom_op_symbolic("aten::max_unpool2d", max_unpool2d, opset)


def onnx_name(name, opset):
    return f"{name}.opset{opset}.onnx"


def export(out, models, opset):
    os.makedirs(out, exist_ok=True)
    _register_symbolics(opset)
    for name in models:
        model = build(name)
        path = os.path.join(out, onnx_name(name, opset))
        x = torch.from_numpy(images(name, 0))
        # The batch is fixed: ENet's unpooling shapes are constants of the export.
        torch.onnx.export(model, x, path + ".tmp", opset_version=opset, input_names=["input"],
                          output_names=["logits"], do_constant_folding=True)
        # The class names, for `umwelt segment`.
        m = onnx.load(path + ".tmp")
        onnx.helper.set_model_props(m, {"labels": LABELS[name]})
        onnx.save(m, path + ".tmp")
        os.replace(path + ".tmp", path)
        print(f"wrote {path}")


def refs(out, models):
    """Inputs and eager PyTorch outputs in f32 and in f64 (the same weights in double)."""
    os.makedirs(out, exist_ok=True)
    manifest = {"seed": SEED, "models": {}}
    for name in models:
        model = build(name)
        x = images(name, 1000)
        with torch.no_grad():
            y32 = model(torch.from_numpy(x)).numpy()
            y64 = model.double()(torch.from_numpy(x).double()).numpy()
        files = {"input": f"{name}.input.npy", "output": f"{name}.output.npy", "output_f64": f"{name}.output_f64.npy"}
        np.save(os.path.join(out, files["input"]), x)
        np.save(os.path.join(out, files["output"]), y32.astype(np.float32))
        np.save(os.path.join(out, files["output_f64"]), y64)
        manifest["models"][name] = dict(files, input_shape=list(x.shape), output_shape=list(y32.shape),
                                        output_rms=float(np.sqrt((y64 ** 2).mean())))
        print(f"wrote {name}: input {list(x.shape)}, output {list(y32.shape)}, "
              f"|f32 - f64| max {np.abs(y32 - y64).max():.2e}, rms {np.sqrt((y64 ** 2).mean()):.2f}")
    with open(os.path.join(out, "manifest.json.tmp"), "w") as f:
        json.dump(manifest, f, indent=1)
    os.replace(os.path.join(out, "manifest.json.tmp"), os.path.join(out, "manifest.json"))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("command", choices=["export", "refs", "generate"], help="generate = export + refs")
    p.add_argument("--out", required=True, help="output folder (in the build tree)")
    p.add_argument("--opset", type=int, default=13, help="ONNX opset of the export (11-17; default 13)")
    p.add_argument("--models", default=",".join(MODELS), help="comma separated subset of " + ",".join(MODELS))
    args = p.parse_args()
    models = [m for m in args.models.split(",") if m]
    for m in models:
        if m not in MODELS:
            p.error(f"unknown model {m}")
    torch.set_num_threads(2)
    if args.command in ("export", "generate"):
        export(args.out, models, args.opset)
    if args.command in ("refs", "generate"):
        refs(args.out, models)


if __name__ == "__main__":
    main()
