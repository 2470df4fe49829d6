// ONNX's own backend tests (Debian libonnx-testdata) as the importer's
// conformance suite, on every backend: every case the importer claims must match
// the expected outputs within ONNX's runner tolerance; every other case must be
// rejected with an error that names the node and op, never run.
#include <onnx/onnx_pb.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "support/backends.hpp"
#include "umwelt/onnx/import.hpp"

namespace umwelt::test {
namespace {

namespace fs = std::filesystem;
const fs::path kData = "/usr/share/libonnx-testdata/data";

// The ops the issue requires the importer to claim for f32 data.
const std::set<std::string> kListedOps = {
    "Conv", "MaxPool", "AveragePool", "GlobalAveragePool", "Gemm", "MatMul", "Relu", "LeakyRelu", "PRelu",
    "Flatten", "Reshape", "Softmax", "LogSoftmax", "Dropout", "BatchNormalization", "Add", "Mul", "Concat",
    "Identity", "Constant", "ConvTranspose",
    // The small ops of the 2-D segmentation networks.
    "Sigmoid", "Tanh", "HardSigmoid", "HardSwish", "Clip", "Sub", "Div", "Max", "Min", "LRN", "Pad", "ReduceMean",
    "ReduceMax", "ReduceSum"};

// Cases that use only listed ops with f32 data but need something the table
// does not claim, and why. Each must still be rejected with a clear error.
const std::map<std::string, std::string> kKnownUnclaimed = {
    {"test_batchnorm_epsilon_training_mode", "training mode"},
    {"test_batchnorm_example_training_mode", "training mode"},
    {"test_dropout_default_mask", "mask output"},
    {"test_dropout_default_mask_ratio", "mask output"},
    {"test_dropout_random_old", "training (is_test 0)"},
};

struct Case {
  fs::path dir;
  std::string name;  // "node/test_relu"
};

std::vector<Case> all_cases() {
  std::vector<Case> out;
  for (const char* group : {"node", "pytorch-converted", "pytorch-operator", "simple"}) {
    if (!fs::exists(kData / group)) continue;
    for (const auto& e : fs::directory_iterator(kData / group))
      if (fs::exists(e.path() / "model.onnx")) out.push_back({e.path(), std::string(group) + "/" + e.path().filename().string()});
  }
  std::sort(out.begin(), out.end(), [](const Case& a, const Case& b) { return a.name < b.name; });
  return out;
}

// Does the model use only listed ops, with f32 graph inputs and outputs?
bool only_listed_f32(const fs::path& model) {
  std::ifstream f(model, std::ios::binary);
  ::onnx::ModelProto m;
  if (!m.ParseFromIstream(&f)) return false;
  for (const auto& n : m.graph().node())
    if (!kListedOps.count(n.op_type())) return false;
  auto f32 = [](const ::onnx::ValueInfoProto& v) {
    return v.type().has_tensor_type() && v.type().tensor_type().elem_type() == ::onnx::TensorProto_DataType_FLOAT;
  };
  for (const auto& v : m.graph().input())
    if (!f32(v)) return false;
  for (const auto& v : m.graph().output())
    if (!f32(v)) return false;
  return true;
}

std::vector<fs::path> sorted_files(const fs::path& dir, const std::string& prefix) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().rfind(prefix, 0) == 0) out.push_back(e.path());
  // input_0 .. input_N: numeric order.
  std::sort(out.begin(), out.end(), [&](const fs::path& a, const fs::path& b) {
    auto idx = [&](const fs::path& p) { return std::stoi(p.stem().string().substr(prefix.size())); };
    return idx(a) < idx(b);
  });
  return out;
}

// ONNX's runner: |got - want| <= atol + rtol * |want|, NaN matching NaN.
std::string compare(const nn::HostTensor& got, const nn::HostTensor& want) {
  if (got.shape != want.shape) return "shape " + to_string(got.shape) + " != expected " + to_string(want.shape);
  for (std::size_t i = 0; i < got.data.size(); ++i) {
    const double g = got.data[i], w = want.data[i];
    if (std::isnan(w) && std::isnan(g)) continue;
    if (std::isinf(w) && g == w) continue;
    if (!(std::abs(g - w) <= 1e-7 + 1e-3 * std::abs(w))) {
      std::ostringstream ss;
      ss << "element " << i << ": " << g << " != expected " << w;
      return ss.str();
    }
  }
  return "";
}

// Cases whose graph inputs named here carry a shape the graph needs as a
// constant: the test binds them to their test-data values at import
// (ImportOptions::constant_inputs); the other inputs are fed as usual.
const std::map<std::string, std::vector<std::string>> kConstantInputs = {
    {"test_maxunpool_export_with_output_shape", {"output_shape"}},
};

// Cases of the integer ops (u32 inside the graph, INT64 in the files) that must
// be claimed and pass; select_last_index = 1 must be rejected.
const std::vector<std::string> kIntegerCases = {
    "test_maxpool_with_argmax_2d_precomputed_pads",  "test_maxpool_with_argmax_2d_precomputed_strides",
    "test_maxunpool_export_with_output_shape",       "test_maxunpool_export_without_output_shape",
    "test_argmax_default_axis_example",              "test_argmax_default_axis_random",
    "test_argmax_keepdims_example",                  "test_argmax_keepdims_random",
    "test_argmax_negative_axis_keepdims_example",    "test_argmax_negative_axis_keepdims_random",
    "test_argmax_no_keepdims_example",               "test_argmax_no_keepdims_random"};

// ONNX's Resize and Upsample cases feed scales, sizes and roi as graph inputs;
// umwelt needs them at load (static shapes), so they are bound to the values of
// test_data_set_0 as initializers. Returns the model's bytes and which inputs remain.
std::string bind_load_inputs(const fs::path& dir, std::set<std::size_t>& bound) {
  std::ifstream f(dir / "model.onnx", std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  std::string bytes = ss.str();
  ::onnx::ModelProto m;
  if (!m.ParseFromString(bytes)) return bytes;
  std::set<std::string> wanted;
  for (const auto& n : m.graph().node())
    if (n.op_type() == "Resize" || n.op_type() == "Upsample")
      for (int i = 1; i < n.input_size(); ++i) wanted.insert(n.input(i));
  const auto inputs = sorted_files(dir / "test_data_set_0", "input_");
  ::onnx::GraphProto* g = m.mutable_graph();
  bool changed = false;
  for (int i = 0; i < g->input_size(); ++i) {
    if (!wanted.count(g->input(i).name()) || std::size_t(i) >= inputs.size()) continue;
    std::ifstream t(inputs[std::size_t(i)], std::ios::binary);
    ::onnx::TensorProto* init = g->add_initializer();
    if (!init->ParseFromIstream(&t)) return bytes;
    init->set_name(g->input(i).name());
    bound.insert(std::size_t(i));
    changed = true;
  }
  if (!changed) return bytes;
  ::onnx::GraphProto kept = *g;
  kept.clear_input();
  for (int i = 0; i < g->input_size(); ++i)
    if (!bound.count(std::size_t(i))) *kept.add_input() = g->input(i);
  *g = kept;
  return m.SerializeAsString();
}

// The graph input names of a model file in order, initializers excluded.
std::vector<std::string> model_inputs(const fs::path& model) {
  std::ifstream f(model, std::ios::binary);
  ::onnx::ModelProto m;
  std::vector<std::string> out;
  if (!m.ParseFromIstream(&f)) return out;
  std::set<std::string> inits;
  for (const auto& t : m.graph().initializer()) inits.insert(t.name());
  for (const auto& v : m.graph().input())
    if (!inits.count(v.name())) out.push_back(v.name());
  return out;
}

// Integer outputs against the INT64 expected values: equal.
std::string compare_ints(const std::vector<std::uint32_t>& got, const Shape& shape, const onnx::IntTensor& want) {
  if (shape != want.shape) return "shape " + to_string(shape) + " != expected " + to_string(want.shape);
  for (std::size_t i = 0; i < got.size(); ++i)
    if (std::int64_t(got[i]) != want.data[i])
      return "element " + std::to_string(i) + ": " + std::to_string(got[i]) + " != expected " +
             std::to_string(want.data[i]);
  return "";
}

class OnnxConformance : public BackendTest {
 protected:
  // One test data set through the device run (Network::run on tensors), for
  // graphs with integer inputs or outputs: u32 inputs uploaded from the INT64
  // files, u32 outputs downloaded and compared with them exactly.
  std::vector<std::string> run_on_device(nn::Network& net, const std::vector<fs::path>& in_files,
                                         const std::vector<fs::path>& out_files) {
    const nn::Graph& g = net.graph();
    std::map<std::string, Tensor> inputs, outputs;
    std::vector<std::string> diffs;
    if (in_files.size() != g.inputs().size()) return {"test data has " + std::to_string(in_files.size()) + " inputs"};
    for (std::size_t i = 0; i < g.inputs().size(); ++i) {
      const nn::ValueId v = g.inputs()[i];
      Tensor t;
      if (g.dtype(v) == DType::u32) {
        const onnx::IntTensor x = onnx::load_int_tensor(in_files[i].string());
        std::vector<std::uint32_t> u(x.data.begin(), x.data.end());
        t = ctx().tensor(DType::u32, x.shape);
        t.upload(u);
      } else {
        const nn::HostTensor x = onnx::load_tensor(in_files[i].string());
        t = ctx().tensor(DType::f32, x.shape);
        t.upload(x.data);
      }
      inputs[g.values()[v].name] = t;
    }
    net.run(inputs, outputs);
    if (out_files.size() != g.outputs().size()) return {"test data has " + std::to_string(out_files.size()) + " outputs"};
    for (std::size_t o = 0; o < g.outputs().size(); ++o) {
      const auto& [v, name] = g.outputs()[o];
      const Tensor& t = outputs.at(name);
      std::string diff;
      if (g.dtype(v) == DType::u32) {
        diff = compare_ints(t.download<std::uint32_t>(), t.shape(), onnx::load_int_tensor(out_files[o].string()));
      } else {
        diff = compare({t.shape(), t.download<float>()}, onnx::load_tensor(out_files[o].string()));
      }
      diffs.push_back(diff);
    }
    return diffs;
  }
};

TEST_P(OnnxConformance, TestdataCasesPassOrAreRejected) {
  const auto cases = all_cases();
  if (cases.empty()) GTEST_SKIP() << "no ONNX test data under " << kData << " (Debian package libonnx-testdata)";
  std::size_t passed = 0, rejected = 0;
  std::set<std::string> claimed;
  for (const Case& c : cases) {
    onnx::Model model;
    std::set<std::size_t> bound;  // inputs bound at load
    const std::string base = c.dir.filename().string();
    onnx::ImportOptions options;
    if (auto b = kConstantInputs.find(base); b != kConstantInputs.end()) {
      const auto names = model_inputs(c.dir / "model.onnx");
      const auto files = sorted_files(c.dir / "test_data_set_0", "input_");
      for (std::size_t i = 0; i < names.size() && i < files.size(); ++i)
        if (std::find(b->second.begin(), b->second.end(), names[i]) != b->second.end()) {
          options.constant_inputs[names[i]] = onnx::load_int_tensor(files[i].string()).data;
          bound.insert(i);
        }
    }
    try {
      const std::string bytes = bind_load_inputs(c.dir, bound);
      model = onnx::parse_model(bytes.data(), bytes.size(), (c.dir / "model.onnx").string(), options);
    } catch (const Error& e) {
      ++rejected;
      const std::string msg = e.what();
      if (std::getenv("UMWELT_ONNX_REJECTIONS")) std::printf("[ rejected ] %s: %s\n", c.name.c_str(), msg.c_str());
      EXPECT_EQ(e.code(), ErrorCode::invalid_argument) << c.name << ": " << msg;
      // The error names the file and, for node-level causes, the node and its op.
      EXPECT_NE(msg.find("model.onnx: "), std::string::npos) << c.name << ": " << msg;
      const bool must = only_listed_f32(c.dir / "model.onnx") && !kKnownUnclaimed.count(c.dir.filename().string());
      EXPECT_FALSE(must) << c.name << " uses only listed ops with f32 data but was rejected: " << msg;
      continue;
    }
    claimed.insert(c.dir.filename().string());
    try {
      nn::Network net(ctx(), std::move(model.graph));
      bool ok = true;
      for (const auto& e : fs::directory_iterator(c.dir)) {
        if (!e.is_directory() || e.path().filename().string().rfind("test_data_set_", 0) != 0) continue;
        std::vector<fs::path> in_files;
        const auto all_in = sorted_files(e.path(), "input_");
        for (std::size_t i = 0; i < all_in.size(); ++i)
          if (!bound.count(i)) in_files.push_back(all_in[i]);
        const auto out_files = sorted_files(e.path(), "output_");
        bool integer = false;
        for (nn::ValueId v : net.graph().inputs()) integer = integer || net.graph().dtype(v) != DType::f32;
        for (const auto& o : net.graph().outputs()) integer = integer || net.graph().dtype(o.first) != DType::f32;
        if (integer) {
          const auto diffs = run_on_device(net, in_files, out_files);
          for (std::size_t o = 0; o < diffs.size(); ++o)
            if (!diffs[o].empty()) {
              ok = false;
              ADD_FAILURE() << c.name << " " << e.path().filename().string() << " output " << o << ": " << diffs[o];
            }
          continue;
        }
        std::vector<nn::HostTensor> inputs, want;
        for (const auto& p : in_files) inputs.push_back(onnx::load_tensor(p.string()));
        for (const auto& p : out_files) want.push_back(onnx::load_tensor(p.string()));
        const auto got = net.run(inputs);
        ASSERT_EQ(got.size(), want.size()) << c.name;
        for (std::size_t o = 0; o < got.size(); ++o) {
          const std::string diff = compare(got[o], want[o]);
          if (!diff.empty()) {
            ok = false;
            ADD_FAILURE() << c.name << " " << e.path().filename().string() << " output " << o << ": " << diff;
          }
        }
      }
      passed += ok;
    } catch (const Error& e) {
      ADD_FAILURE() << c.name << " was claimed but failed to run: " << e.what();
    }
  }
  std::printf("[ onnx     ] %s: %zu cases, %zu claimed (%zu passed), %zu rejected\n", GetParam().name.c_str(),
              cases.size(), claimed.size(), passed, rejected);
  EXPECT_FALSE(claimed.empty());
  for (const char* must : {"test_conv_with_strides_padding", "test_conv_with_strides_no_padding", "test_gemm_alpha",
                           "test_gemm_transposeA", "test_gemm_default_vector_bias", "test_relu", "test_Conv3d",
                           "test_Linear", "test_flatten_axis0", "test_concat_3d_axis_1", "test_BatchNorm3d_eval",
                           "test_maxpool_2d_default", "test_maxpool_3d_default", "test_MaxPool3d", "test_softmax_axis_0",
                           "test_logsoftmax_default_axis", "test_PReLU_3d", "test_globalaveragepool", "test_matmul_4d",
                           "test_transpose_default", "test_Linear_no_bias", "test_convtranspose",
                           "test_convtranspose_1d", "test_convtranspose_3d", "test_convtranspose_autopad_same",
                           "test_convtranspose_dilations", "test_convtranspose_kernel_shape",
                           "test_convtranspose_output_shape", "test_convtranspose_pad", "test_convtranspose_pads",
                           "test_convtranspose_with_kernel", "test_ConvTranspose2d", "test_ConvTranspose2d_no_bias",
                           "test_operator_convtranspose",
                           "test_upsample_nearest",
                           "test_resize_downsample_scales_linear", "test_resize_downsample_scales_linear_align_corners",
                           "test_resize_downsample_scales_nearest", "test_resize_downsample_sizes_linear_pytorch_half_pixel",
                           "test_resize_downsample_sizes_nearest", "test_resize_downsample_sizes_nearest_tf_half_pixel_for_nn",
                           "test_resize_upsample_scales_linear", "test_resize_upsample_scales_linear_align_corners",
                           "test_resize_upsample_scales_nearest", "test_resize_upsample_sizes_nearest",
                           "test_resize_upsample_sizes_nearest_ceil_half_pixel",
                           "test_resize_upsample_sizes_nearest_floor_align_corners",
                           "test_resize_upsample_sizes_nearest_round_prefer_ceil_asymmetric"})
    EXPECT_TRUE(claimed.count(must)) << must << " must be claimed";
  for (const std::string& must : kIntegerCases) EXPECT_TRUE(claimed.count(must)) << must << " must be claimed";
  for (const std::string& name : kIntegerCases) {
    if (name.rfind("test_argmax_", 0) != 0) continue;
    EXPECT_FALSE(claimed.count(name + "_select_last_index")) << name << "_select_last_index must be rejected";
  }
}

UMWELT_INSTANTIATE_BACKENDS(OnnxConformance);

}  // namespace
}  // namespace umwelt::test
