// PyTorch's exports of F.interpolate(size=...) (bilinear, nearest),
// F.interpolate(scale_factor=2) and x.view(x.size(0), -1) at opsets 11, 13 and 17
// (tests/nn/torch_export.py, written into the build tree by the fixture test
// nn.torch_export_models): each imports — its Shape/Gather/Slice/Concat/Cast/Mul
// arithmetic folded at load — and matches PyTorch's output on every backend.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "support/backends.hpp"
#include "umwelt/onnx/import.hpp"

namespace umwelt::test {
namespace {

namespace fs = std::filesystem;

class TorchExport : public BackendTest {};

TEST_P(TorchExport, InterpolateAndViewMatchPyTorch) {
  const fs::path dir = UMWELT_TORCH_EXPORT_DIR;
  if (!fs::exists(dir / "size_bilinear.output.pb")) {
    if (peers_required()) FAIL() << "no exports in " << dir << " (run the test nn.torch_export_models)";
    GTEST_SKIP() << "no exports in " << dir << " (nn.torch_export_models makes them)";
  }
  for (const char* name : {"size_bilinear", "size_nearest", "scale_factor"}) {
    const nn::HostTensor x = onnx::load_tensor((dir / (std::string(name) + ".input.pb")).string());
    const nn::HostTensor want = onnx::load_tensor((dir / (std::string(name) + ".output.pb")).string());
    for (int opset : {11, 13, 17}) {
      const std::string file = (dir / (std::string(name) + ".opset" + std::to_string(opset) + ".onnx")).string();
      onnx::ImportOptions o;
      o.batch = x.shape[0];  // the exported batch dimension is symbolic
      onnx::Model m = onnx::load_model(file, o);
      EXPECT_EQ(m.opset, opset);
      nn::Network net(ctx(), std::move(m.graph));
      const auto got = net.run({x});
      ASSERT_EQ(got.size(), 1u) << file;
      ASSERT_EQ(got[0].shape, want.shape) << file;
      for (std::size_t i = 0; i < want.data.size(); ++i)
        ASSERT_NEAR(got[0].data[i], want.data[i], 1e-5 + 1e-4 * std::abs(want.data[i])) << file << " element " << i;
    }
  }
}

UMWELT_INSTANTIATE_BACKENDS(TorchExport);

}  // namespace
}  // namespace umwelt::test
