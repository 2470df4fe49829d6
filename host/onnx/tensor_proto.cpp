// onnx.TensorProto decoding with every size checked against the dims before a
// byte is read (files are untrusted input).
#include "tensor_proto.hpp"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "umwelt/error.hpp"

namespace umwelt::onnx {
namespace {

[[noreturn]] void fail(const std::string& what, const std::string& why) {
  throw Error(ErrorCode::invalid_argument, what + ": " + why);
}

template <class T, class Repeated>
std::vector<T> from_repeated(const Repeated& r) {
  return std::vector<T>(r.begin(), r.end());
}

template <class T>
std::vector<T> from_raw(const std::string& raw, std::size_t n, const std::string& what) {
  if (raw.size() != n * sizeof(T))
    fail(what, "raw_data has " + std::to_string(raw.size()) + " bytes, the dims need " +
                   std::to_string(n * sizeof(T)));
  std::vector<T> out(n);
  if (n) std::memcpy(out.data(), raw.data(), raw.size());  // ONNX raw data is little-endian, like the host
  return out;
}

}  // namespace

std::string dtype_name(int t) {
  const std::string name = ::onnx::TensorProto_DataType_Name(static_cast<::onnx::TensorProto_DataType>(t));
  return name.empty() ? "type " + std::to_string(t) : name;
}

DecodedTensor decode(const ::onnx::TensorProto& t, const std::string& what) {
  DecodedTensor d;
  d.dtype = t.data_type();
  if (t.data_location() == ::onnx::TensorProto_DataLocation_EXTERNAL)
    fail(what, "external tensor data is not supported");
  if (t.has_segment()) fail(what, "segmented tensors are not supported");
  std::size_t n = 1;
  for (std::int64_t dim : t.dims()) {
    if (dim < 0) fail(what, "negative dimension " + std::to_string(dim));
    if (dim != 0 && n > kMaxElements / static_cast<std::uint64_t>(dim))
      fail(what, "more than " + std::to_string(kMaxElements) + " elements");
    n *= static_cast<std::size_t>(dim);
    d.shape.push_back(static_cast<std::size_t>(dim));
  }
  const bool raw = t.has_raw_data();
  auto count_check = [&](std::size_t got) {
    if (got != n) fail(what, "holds " + std::to_string(got) + " values, its dims " + to_string(d.shape) + " need " +
                                 std::to_string(n));
  };
  switch (d.dtype) {
    case ::onnx::TensorProto_DataType_FLOAT:
      if (raw) {
        d.f32 = from_raw<float>(t.raw_data(), n, what);
      } else {
        count_check(static_cast<std::size_t>(t.float_data_size()));
        d.f32 = from_repeated<float>(t.float_data());
      }
      break;
    case ::onnx::TensorProto_DataType_INT64:
      if (raw) {
        d.i64 = from_raw<std::int64_t>(t.raw_data(), n, what);
      } else {
        count_check(static_cast<std::size_t>(t.int64_data_size()));
        d.i64 = from_repeated<std::int64_t>(t.int64_data());
      }
      break;
    case ::onnx::TensorProto_DataType_INT32: {
      std::vector<std::int32_t> v;
      if (raw) {
        v = from_raw<std::int32_t>(t.raw_data(), n, what);
      } else {
        count_check(static_cast<std::size_t>(t.int32_data_size()));
        v = from_repeated<std::int32_t>(t.int32_data());
      }
      d.i64.assign(v.begin(), v.end());
      break;
    }
    case ::onnx::TensorProto_DataType_BOOL: {
      // Stored one per byte in raw data, else as int32 values.
      if (raw) {
        if (t.raw_data().size() != n) fail(what, "raw_data size does not match its dims");
        for (char c : t.raw_data()) d.i64.push_back(c != 0);
      } else {
        count_check(static_cast<std::size_t>(t.int32_data_size()));
        for (auto v : t.int32_data()) d.i64.push_back(v != 0);
      }
      break;
    }
    default:
      fail(what, "has dtype " + dtype_name(d.dtype) + "; only FLOAT (and INT64/INT32/BOOL constants) are supported");
  }
  return d;
}

std::string read_file(const std::string& path) {
  // Only a regular file, sized before it is read: /dev/zero or a FIFO is refused
  // instead of read without end, and a file protobuf cannot parse is not read.
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec) throw Error(ErrorCode::io, path + ": cannot open (" + ec.message() + ")");
  if (!std::filesystem::is_regular_file(status)) fail(path, "not a regular file");
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw Error(ErrorCode::io, path + ": cannot read its size (" + ec.message() + ")");
  if (size > static_cast<std::uintmax_t>(std::numeric_limits<int>::max()))
    fail(path, "is " + std::to_string(size) + " bytes, more than the 2 GiB a protobuf message may have");
  std::ifstream f(path, std::ios::binary);
  if (!f) throw Error(ErrorCode::io, path + ": cannot open");
  std::string bytes(static_cast<std::size_t>(size), '\0');
  f.read(bytes.data(), static_cast<std::streamsize>(size));
  if (static_cast<std::uintmax_t>(f.gcount()) != size) throw Error(ErrorCode::io, path + ": read failed");
  return bytes;
}

nn::HostTensor parse_tensor(const void* data, std::size_t bytes, const std::string& what) {
  ::onnx::TensorProto t;
  if (bytes > static_cast<std::size_t>(std::numeric_limits<int>::max()) || !t.ParseFromArray(data, static_cast<int>(bytes)))
    fail(what, "not a valid serialized onnx.TensorProto");
  DecodedTensor d = decode(t, what);
  if (d.dtype != ::onnx::TensorProto_DataType_FLOAT) fail(what, "has dtype " + dtype_name(d.dtype) + ", not FLOAT");
  return {d.shape, std::move(d.f32)};
}

nn::HostTensor load_tensor(const std::string& path) {
  const std::string bytes = read_file(path);
  return parse_tensor(bytes.data(), bytes.size(), path);
}

IntTensor parse_int_tensor(const void* data, std::size_t bytes, const std::string& what) {
  ::onnx::TensorProto t;
  if (bytes > static_cast<std::size_t>(std::numeric_limits<int>::max()) || !t.ParseFromArray(data, static_cast<int>(bytes)))
    fail(what, "not a valid serialized onnx.TensorProto");
  DecodedTensor d = decode(t, what);
  if (d.dtype == ::onnx::TensorProto_DataType_FLOAT) fail(what, "has dtype FLOAT, not an integer type");
  return {d.shape, std::move(d.i64)};
}

IntTensor load_int_tensor(const std::string& path) {
  const std::string bytes = read_file(path);
  return parse_int_tensor(bytes.data(), bytes.size(), path);
}

}  // namespace umwelt::onnx
