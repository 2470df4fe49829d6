#!/usr/bin/python3
"""Small PyTorch models using F.interpolate and x.view(x.size(0), -1), exported to
ONNX at opsets 11, 13 and 17 with a dynamic batch, with an input and PyTorch's
output (TensorProto .pb files) for tests/nn/torch_export_test.cpp.
Usage: torch_export.py OUT_DIR"""
import os
import sys

import numpy as np
import onnx
import onnx.numpy_helper
import torch
import torch.nn.functional as F


class SizeBilinear(torch.nn.Module):  # conv -> interpolate(size, bilinear) -> view(N, -1) -> linear
    def __init__(self):
        super().__init__()
        self.conv = torch.nn.Conv2d(2, 3, 3, padding=1)
        self.fc = torch.nn.Linear(3 * 7 * 9, 4)

    def forward(self, x):
        y = F.interpolate(self.conv(x), size=(7, 9), mode="bilinear", align_corners=False)
        return self.fc(y.view(y.size(0), -1))


class SizeNearest(torch.nn.Module):  # size from the input's own shape: integer Mul on Shape
    def forward(self, x):
        return F.interpolate(x, size=(x.size(2) * 2, 10), mode="nearest")


class ScaleFactor(torch.nn.Module):  # scale_factor=2: nearest and bilinear align_corners
    def forward(self, x):
        a = F.interpolate(x, scale_factor=2, mode="nearest")
        b = F.interpolate(x, scale_factor=2, mode="bilinear", align_corners=True)
        return a + b


def main():
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    torch.manual_seed(0)
    x = torch.rand(2, 2, 5, 6) * 2 - 1
    for name, model in [("size_bilinear", SizeBilinear()), ("size_nearest", SizeNearest()),
                        ("scale_factor", ScaleFactor())]:
        model.eval()
        with torch.no_grad():
            y = model(x)
        for opset in (11, 13, 17):
            path = os.path.join(out, f"{name}.opset{opset}.onnx")
            torch.onnx.export(model, x, path, opset_version=opset, input_names=["x"], output_names=["y"],
                              dynamic_axes={"x": {0: "N"}, "y": {0: "N"}})
            onnx.checker.check_model(onnx.load(path))
        for tag, t in (("input", x), ("output", y)):
            with open(os.path.join(out, f"{name}.{tag}.pb"), "wb") as f:
                f.write(onnx.numpy_helper.from_array(t.numpy().astype(np.float32)).SerializeToString())


if __name__ == "__main__":
    main()
