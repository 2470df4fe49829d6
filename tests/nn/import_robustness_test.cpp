// Bad files never crash the importers: malformed or truncated ONNX models,
// tensors whose data disagree with their dims, absurd dimensions, unsupported
// ops and attributes, and malformed .npy files all give Error(invalid_argument)
// naming the input and the cause. Host-only (no device).
#include <onnx/onnx_pb.h>
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <cstdio>
#include <cstring>
#include <tuple>
#include <filesystem>
#include <fstream>

#include "umwelt/error.hpp"
#include "umwelt/io/npy.hpp"
#include "umwelt/onnx/import.hpp"

namespace umwelt::test {
namespace {

// A model: x [1, 2, 5, 5] -> Conv(w [3, 2, 3, 3], pads 1) -> Relu -> y.
::onnx::ModelProto conv_model() {
  ::onnx::ModelProto m;
  m.set_ir_version(8);
  m.add_opset_import()->set_version(13);
  auto* g = m.mutable_graph();
  auto value = [](::onnx::ValueInfoProto* v, const char* name, std::vector<std::int64_t> dims) {
    v->set_name(name);
    auto* t = v->mutable_type()->mutable_tensor_type();
    t->set_elem_type(::onnx::TensorProto_DataType_FLOAT);
    for (auto d : dims) t->mutable_shape()->add_dim()->set_dim_value(d);
  };
  value(g->add_input(), "x", {1, 2, 5, 5});
  value(g->add_output(), "y", {1, 3, 5, 5});
  auto* w = g->add_initializer();
  w->set_name("w");
  w->set_data_type(::onnx::TensorProto_DataType_FLOAT);
  for (auto d : {3, 2, 3, 3}) w->add_dims(d);
  for (int i = 0; i < 54; ++i) w->add_float_data(0.01f * float(i));
  auto* conv = g->add_node();
  conv->set_op_type("Conv");
  conv->set_name("conv0");
  conv->add_input("x");
  conv->add_input("w");
  conv->add_output("c");
  auto* pads = conv->add_attribute();
  pads->set_name("pads");
  pads->set_type(::onnx::AttributeProto::INTS);
  for (int i = 0; i < 4; ++i) pads->add_ints(1);
  auto* relu = g->add_node();
  relu->set_op_type("Relu");
  relu->set_name("relu0");
  relu->add_input("c");
  relu->add_output("y");
  return m;
}

std::string import_error(const ::onnx::ModelProto& m) {
  const std::string bytes = m.SerializeAsString();
  try {
    onnx::parse_model(bytes.data(), bytes.size(), "m.onnx");
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::invalid_argument) << e.what();
    return e.what();
  }
  return "";
}

TEST(OnnxImport, ValidModelImports) {
  const std::string bytes = conv_model().SerializeAsString();
  const onnx::Model m = onnx::parse_model(bytes.data(), bytes.size(), "m.onnx");
  ASSERT_EQ(m.graph.layers().size(), 1u);  // Relu fused into the conv
  EXPECT_EQ(m.graph.layers()[0].activation, ops::Activation::relu);
  EXPECT_EQ(m.graph.shape(m.graph.outputs()[0].first), (Shape{1, 3, 5, 5}));
}

TEST(OnnxImport, GarbageAndTruncatedFilesAreErrors) {
  EXPECT_NE(import_error(::onnx::ModelProto{}), "");  // no opset
  // What a file that is no model is, not "imports no opset" (which zero bytes and
  // other messages, e.g. a tensor, would parse to).
  EXPECT_EQ(import_error(::onnx::ModelProto{}), "m.onnx: is empty (0 bytes), not an ONNX model");
  ::onnx::TensorProto tensor;
  tensor.add_dims(3);
  tensor.set_data_type(::onnx::TensorProto_DataType_FLOAT);
  tensor.add_float_data(1.f);
  const std::string tensor_bytes = tensor.SerializeAsString();
  try {
    onnx::parse_model(tensor_bytes.data(), tensor_bytes.size(), "x.pb");
    ADD_FAILURE() << "a tensor imported as a model";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "x.pb: not an ONNX model (it has no graph)");
  }
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "umwelt-model-dir.onnx";
  std::filesystem::create_directories(dir);
  try {
    onnx::load_model(dir.string());
    ADD_FAILURE() << "a directory imported as a model";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), dir.string() + ": is a directory, not an ONNX model file");
  }
  std::filesystem::remove(dir);
  // Names and op types from the file are escaped in messages, not sent to the terminal.
  auto junk_op = conv_model();
  junk_op.mutable_graph()->mutable_node(0)->set_op_type("Conv\x1b[2J\x9b");
  const std::string escaped = import_error(junk_op);
  EXPECT_NE(escaped.find("m.onnx: node `conv0` (Conv\\x1b[2J\\x9b): op `Conv\\x1b[2J\\x9b` is not supported"),
            std::string::npos)
      << escaped;
  EXPECT_EQ(escaped.find('\x1b'), std::string::npos) << escaped;
  auto no_opset = conv_model();
  no_opset.clear_opset_import();
  EXPECT_NE(import_error(no_opset).find("imports no opset of the default ONNX domain"), std::string::npos);
  const std::string bytes = conv_model().SerializeAsString();
  // Every prefix: either a protobuf parse error or an import error, never a crash.
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    try {
      onnx::parse_model(bytes.data(), n, "cut.onnx");
      ADD_FAILURE() << "a model cut to " << n << " of " << bytes.size() << " bytes imported";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::invalid_argument);
      EXPECT_EQ(std::string(e.what()).rfind("cut.onnx: ", 0), 0u) << e.what();
    }
  }
  const std::string junk(300, '\xff');
  EXPECT_THROW(onnx::parse_model(junk.data(), junk.size(), "junk"), Error);
}

TEST(OnnxImport, TensorsMustAgreeWithTheirDims) {
  auto m = conv_model();
  m.mutable_graph()->mutable_initializer(0)->add_float_data(1.f);  // 55 values for 54
  EXPECT_NE(import_error(m).find("initializer `w`: holds 55 values"), std::string::npos) << import_error(m);
  m = conv_model();
  auto* w = m.mutable_graph()->mutable_initializer(0);
  w->clear_float_data();
  w->set_raw_data(std::string(10, '\0'));
  EXPECT_NE(import_error(m).find("raw_data has 10 bytes"), std::string::npos) << import_error(m);
  m = conv_model();
  m.mutable_graph()->mutable_initializer(0)->set_dims(0, std::int64_t(1) << 40);  // absurd
  EXPECT_NE(import_error(m).find("more than"), std::string::npos) << import_error(m);
  m = conv_model();
  m.mutable_graph()->mutable_initializer(0)->set_dims(0, -3);
  EXPECT_NE(import_error(m).find("negative dimension"), std::string::npos) << import_error(m);
  m = conv_model();
  m.mutable_graph()->mutable_input(0)->mutable_type()->mutable_tensor_type()->mutable_shape()->mutable_dim(2)->set_dim_value(
      std::int64_t(1) << 50);
  EXPECT_NE(import_error(m).find("dimension"), std::string::npos) << import_error(m);
}

TEST(OnnxImport, UnsupportedThingsNameNodeOpAndAttribute) {
  auto m = conv_model();
  m.mutable_graph()->mutable_node(1)->set_op_type("Softsign");
  EXPECT_NE(import_error(m).find("node `relu0` (Softsign): op `Softsign` is not supported"), std::string::npos)
      << import_error(m);
  m = conv_model();
  auto* a = m.mutable_graph()->mutable_node(0)->add_attribute();
  a->set_name("auto_pad");
  a->set_type(::onnx::AttributeProto::STRING);
  a->set_s("SOMETIMES");
  EXPECT_NE(import_error(m).find("node `conv0` (Conv): attribute `auto_pad` = `SOMETIMES` is not supported"),
            std::string::npos)
      << import_error(m);
  m = conv_model();
  a = m.mutable_graph()->mutable_node(0)->add_attribute();
  a->set_name("frobnicate");
  a->set_type(::onnx::AttributeProto::INT);
  EXPECT_NE(import_error(m).find("attribute `frobnicate` is not supported"), std::string::npos) << import_error(m);
  m = conv_model();
  m.mutable_graph()->mutable_input(0)->mutable_type()->mutable_tensor_type()->set_elem_type(
      ::onnx::TensorProto_DataType_INT32);
  EXPECT_NE(import_error(m).find("dtype INT32; only FLOAT and INT64 (as u32) are supported"), std::string::npos)
      << import_error(m);
  // INT64 is a u32 value, which Conv does not take.
  m = conv_model();
  m.mutable_graph()->mutable_input(0)->mutable_type()->mutable_tensor_type()->set_elem_type(
      ::onnx::TensorProto_DataType_INT64);
  EXPECT_NE(import_error(m).find("(Conv): layer `conv0`: operand 0 is u32; `conv` takes f32 there"), std::string::npos)
      << import_error(m);
  m = conv_model();
  m.mutable_opset_import(0)->set_version(18);
  EXPECT_NE(import_error(m).find("opset 18"), std::string::npos) << import_error(m);
  m = conv_model();
  m.mutable_graph()->mutable_output(0)->mutable_type()->mutable_tensor_type()->mutable_shape()->mutable_dim(1)->set_dim_value(4);
  EXPECT_NE(import_error(m).find("declared [1,4,5,5] but computes [1,3,5,5]"), std::string::npos) << import_error(m);
}

TEST(OnnxImport, ShapeArithmeticOnRunTimeValuesIsRefused) {
  // Floor and Gather fold only on values known at load; on the conv's output they
  // are refused, naming the node; Resize needs its scales at load.
  auto m = conv_model();
  m.mutable_graph()->mutable_node(1)->set_op_type("Floor");
  EXPECT_NE(import_error(m).find("node `relu0` (Floor): is supported only on values known at load"), std::string::npos)
      << import_error(m);
  m = conv_model();
  auto* r = m.mutable_graph()->mutable_node(1);
  r->set_op_type("Resize");
  r->add_input("");
  r->add_input("c");
  EXPECT_NE(import_error(m).find("(Resize): input `scales` (`c`) must be a FLOAT tensor known at load"),
            std::string::npos)
      << import_error(m);
  m = conv_model();
  r = m.mutable_graph()->mutable_node(1);
  r->set_op_type("Resize");
  auto* mode = r->add_attribute();
  mode->set_name("mode");
  mode->set_type(::onnx::AttributeProto::STRING);
  mode->set_s("cubic");
  EXPECT_NE(import_error(m).find("attribute `mode` = `cubic` is not supported"), std::string::npos) << import_error(m);
}

// ---- .npy -------------------------------------------------------------------

std::string npy_bytes(const std::string& descr, const std::string& shape, std::size_t data_bytes,
                      const std::string& order = "False") {
  std::string header = "{'descr': '" + descr + "', 'fortran_order': " + order + ", 'shape': " + shape + ", }\n";
  std::string out = "\x93NUMPY";
  out += '\x01';
  out += '\x00';
  out += static_cast<char>(header.size() & 255);
  out += static_cast<char>(header.size() >> 8);
  return out + header + std::string(data_bytes, '\x01');
}

TEST(Npy, RoundTripAndDtypes) {
  const std::string path = (std::filesystem::temp_directory_path() / "umwelt_npy_test.npy").string();
  io::write_npy(path, {2, 3}, {1, 2, 3, 4, 5, -6.5f});
  const io::NpyArray a = io::read_npy(path);
  EXPECT_EQ(a.type, io::NpyType::f32);
  EXPECT_EQ(a.shape, (Shape{2, 3}));
  EXPECT_EQ(io::to_f32(a), (std::vector<float>{1, 2, 3, 4, 5, -6.5f}));
  io::write_npy(path, {5}, {1, 2, 3, 4, 5});
  EXPECT_EQ(io::read_npy(path).shape, (Shape{5}));
  std::remove(path.c_str());

  std::string b = npy_bytes("<i8", "(2,)", 16);
  const io::NpyArray i = io::parse_npy(b.data(), b.size(), "i.npy");
  EXPECT_EQ(i.type, io::NpyType::i64);
  EXPECT_EQ(io::to_f32(i)[0], float(0x0101010101010101ll));
  b = npy_bytes("|b1", "(3, 1)", 3);
  EXPECT_EQ(io::to_f32(io::parse_npy(b.data(), b.size(), "b.npy")), (std::vector<float>{1, 1, 1}));
  b = npy_bytes("<f8", "()", 8);
  EXPECT_EQ(io::parse_npy(b.data(), b.size(), "s.npy").shape, Shape{});
}

TEST(Npy, BadFilesAreErrors) {
  auto error = [](const std::string& b) -> std::string {
    try {
      io::parse_npy(b.data(), b.size(), "bad.npy");
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::invalid_argument);
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error("hello").find("bad magic"), std::string::npos);
  EXPECT_NE(error(npy_bytes("<f4", "(2, 3)", 23)).find("holds 23 data bytes"), std::string::npos);
  EXPECT_NE(error(npy_bytes(">f4", "(2,)", 8)).find("dtype '>f4' is not supported"), std::string::npos);
  EXPECT_NE(error(npy_bytes("<f2", "(2,)", 4)).find("not supported"), std::string::npos);
  EXPECT_NE(error(npy_bytes("<f4", "(2,)", 8, "True")).find("Fortran"), std::string::npos);
  EXPECT_NE(error(npy_bytes("<f4", "(99999999999, 99999999999)", 8)).find("too large"), std::string::npos);
  EXPECT_NE(error(npy_bytes("<f4", "(-2,)", 8)).find("bad dimension"), std::string::npos);
  EXPECT_NE(error(npy_bytes("<f4", "(2, x)", 8)).find("bad dimension"), std::string::npos);
  // Header bytes in a message are escaped, not sent to the terminal.
  const std::string junk = error(npy_bytes("\x1b[2J\x9b", "(2,)", 8));
  EXPECT_NE(junk.find("dtype '\\x1b[2J\\x9b' is not supported"), std::string::npos) << junk;
  EXPECT_EQ(junk.find('\x1b'), std::string::npos) << junk;
  std::string cut = npy_bytes("<f4", "(2,)", 8);
  for (std::size_t n = 0; n < cut.size(); ++n) EXPECT_NE(error(cut.substr(0, n)), "") << n;
}

// The file readers: the header first, then exactly the data it announces, read
// straight into the result; devices and FIFOs are refused before any read.
std::string read_error(const std::string& path, bool f32) {
  try {
    if (f32) io::read_npy_f32(path);
    else io::read_npy(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

std::string write_temp(const std::string& name, const std::string& bytes) {
  const std::string path = (std::filesystem::temp_directory_path() / name).string();
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

TEST(Npy, FileReadersMatchTheParser) {
  for (const auto& [descr, shape, bytes] : {std::tuple{"<f4", "(3, 2)", 24}, std::tuple{"<i8", "(2,)", 16},
                                            std::tuple{"|b1", "(3, 1)", 3}, std::tuple{"<f8", "()", 8},
                                            std::tuple{"<i4", "(0, 4)", 0}}) {
    std::string b = npy_bytes(descr, shape, std::size_t(bytes));
    for (std::size_t i = b.size() - std::size_t(bytes); i < b.size(); ++i) b[i] = char(i * 37);
    const std::string path = write_temp("umwelt_npy_reader_test.npy", b);
    const io::NpyArray parsed = io::parse_npy(b.data(), b.size(), "mem");
    const io::NpyArray read = io::read_npy(path);
    EXPECT_EQ(read.type, parsed.type) << descr;
    EXPECT_EQ(read.shape, parsed.shape) << descr;
    EXPECT_EQ(read.bytes, parsed.bytes) << descr;
    const io::NpyF32 f = io::read_npy_f32(path);
    EXPECT_EQ(f.type, parsed.type) << descr;
    EXPECT_EQ(f.shape, parsed.shape) << descr;
    const std::vector<float> want = io::to_f32(parsed);
    ASSERT_EQ(f.values.size(), want.size()) << descr;
    for (std::size_t i = 0; i < want.size(); ++i)  // bit patterns: NaNs compare too
      EXPECT_EQ(std::memcmp(&f.values[i], &want[i], 4), 0) << descr << " item " << i;
    const io::NpyHeader h = io::read_npy_header(path);
    EXPECT_EQ(h.shape, parsed.shape) << descr;
    EXPECT_EQ(h.data_bytes, std::size_t(bytes)) << descr;
    EXPECT_EQ(h.data_offset, b.size() - std::size_t(bytes)) << descr;
    std::remove(path.c_str());
  }
  // Larger than the conversion chunk (1 MiB): i32 values, converted in several pieces.
  const std::size_t n = 700000;
  std::string b = npy_bytes("<i4", "(700000,)", 4 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t v = std::int32_t(i) - 5;
    std::memcpy(&b[b.size() - 4 * n + 4 * i], &v, 4);
  }
  const std::string path = write_temp("umwelt_npy_chunks_test.npy", b);
  const io::NpyF32 f = io::read_npy_f32(path);
  ASSERT_EQ(f.values.size(), n);
  EXPECT_EQ(f.values[0], -5.f);
  EXPECT_EQ(f.values[n - 1], float(n - 6));
  std::remove(path.c_str());
}

TEST(Npy, FileReadersRefuseWhatIsNotAFileOfTheRightSize) {
  for (bool f32 : {false, true}) {
    // A device: refused by its type before a byte is read (it used to be read without end).
    EXPECT_NE(read_error("/dev/zero", f32).find("/dev/zero: not a regular file"), std::string::npos);
    // A FIFO with no writer: refused, not waited on.
    const std::string fifo = (std::filesystem::temp_directory_path() / "umwelt_npy_fifo_test").string();
    std::remove(fifo.c_str());
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    EXPECT_NE(read_error(fifo, f32).find("not a regular file"), std::string::npos);
    std::remove(fifo.c_str());
    EXPECT_NE(read_error("/nonexistent/x.npy", f32).find("/nonexistent/x.npy: cannot open"), std::string::npos);
    // A directory.
    EXPECT_NE(read_error(std::filesystem::temp_directory_path().string(), f32).find("not a regular file"),
              std::string::npos);
    // Sizes from the header against the file's size, with the file named.
    std::string path = write_temp("umwelt_npy_short_test.npy", npy_bytes("<f4", "(1000, 1000)", 12));
    EXPECT_NE(read_error(path, f32).find(path + ": holds 12 data bytes, shape [1000,1000] of float32 needs"),
              std::string::npos);
    path = write_temp("umwelt_npy_short_test.npy", npy_bytes("<f4", "(2,)", 9));
    EXPECT_NE(read_error(path, f32).find("holds 9 data bytes"), std::string::npos);
    path = write_temp("umwelt_npy_short_test.npy", "hello, not an array");
    EXPECT_NE(read_error(path, f32).find(path + ": not a .npy file (bad magic)"), std::string::npos);
    const std::string cut = npy_bytes("<f4", "(2,)", 8);
    for (std::size_t n = 0; n < cut.size(); ++n) {
      path = write_temp("umwelt_npy_short_test.npy", cut.substr(0, n));
      EXPECT_NE(read_error(path, f32), "") << n;
    }
    std::remove(path.c_str());
  }
}

}  // namespace
}  // namespace umwelt::test
