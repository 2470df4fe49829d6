// .npy reading and writing (see npy.hpp).
#include "umwelt/io/npy.hpp"

#include <cstring>
#include <fstream>
#include <sstream>

#include "umwelt/error.hpp"
#include "umwelt/file.hpp"
#include "printable.hpp"

namespace umwelt::io {
namespace {

[[noreturn]] void fail(const std::string& what, const std::string& why) {
  throw Error(ErrorCode::invalid_argument, what + ": " + why);
}

std::size_t item_size(NpyType t) {
  switch (t) {
    case NpyType::i64:
    case NpyType::f64:
      return 8;
    case NpyType::boolean:
      return 1;
    default:
      return 4;
  }
}

// The value of `key` in the header dict, up to the next top-level comma or brace.
std::string dict_value(const std::string& header, const std::string& key, const std::string& what) {
  const std::size_t k = header.find("'" + key + "'");
  if (k == std::string::npos) fail(what, "header has no '" + key + "'");
  std::size_t at = header.find(':', k);
  if (at == std::string::npos) fail(what, "header entry '" + key + "' has no value");
  ++at;
  while (at < header.size() && header[at] == ' ') ++at;
  std::size_t end = at;
  if (at < header.size() && header[at] == '(') {
    end = header.find(')', at);
    if (end == std::string::npos) fail(what, "header shape is not closed");
    return header.substr(at, end + 1 - at);
  }
  while (end < header.size() && header[end] != ',' && header[end] != '}') ++end;
  return header.substr(at, end - at);
}

}  // namespace

std::string to_string(NpyType t) {
  switch (t) {
    case NpyType::f32: return "float32";
    case NpyType::i32: return "int32";
    case NpyType::u32: return "uint32";
    case NpyType::i64: return "int64";
    case NpyType::f64: return "float64";
    case NpyType::boolean: return "bool";
  }
  return "?";
}

NpyArray parse_npy(const void* data, std::size_t size, const std::string& what) {
  const auto* p = static_cast<const unsigned char*>(data);
  if (size < 10 || std::memcmp(p, "\x93NUMPY", 6) != 0) fail(what, "not a .npy file (bad magic)");
  const unsigned major = p[6];
  std::size_t header_len = 0, start = 0;
  if (major == 1) {
    header_len = std::size_t(p[8]) | std::size_t(p[9]) << 8;
    start = 10;
  } else if (major == 2 || major == 3) {
    if (size < 12) fail(what, "truncated header");
    header_len = std::size_t(p[8]) | std::size_t(p[9]) << 8 | std::size_t(p[10]) << 16 | std::size_t(p[11]) << 24;
    start = 12;
  } else {
    fail(what, "unsupported .npy format version " + std::to_string(major));
  }
  if (header_len > size - start) fail(what, "truncated header");
  const std::string header(reinterpret_cast<const char*>(p + start), header_len);

  NpyArray a;
  std::string descr = dict_value(header, "descr", what);
  if (descr.size() < 2 || (descr.front() != '\'' && descr.front() != '"')) fail(what, "bad 'descr' " + detail::printable(descr));
  descr = descr.substr(1, descr.size() - 2);
  if (descr == "<f4") a.type = NpyType::f32;
  else if (descr == "<i4") a.type = NpyType::i32;
  else if (descr == "<u4") a.type = NpyType::u32;
  else if (descr == "<i8") a.type = NpyType::i64;
  else if (descr == "<f8") a.type = NpyType::f64;
  else if (descr == "|b1") a.type = NpyType::boolean;
  else fail(what, "dtype '" + detail::printable(descr) + "' is not supported (little-endian f4, i4, u4, i8, f8 or b1)");
  if (dict_value(header, "fortran_order", what).find("False") == std::string::npos)
    fail(what, "Fortran-order arrays are not supported");
  const std::string shape = dict_value(header, "shape", what);
  if (shape.size() < 2 || shape.front() != '(') fail(what, "bad 'shape' " + detail::printable(shape));
  std::stringstream ss(shape.substr(1, shape.size() - 2));
  std::string item;
  while (std::getline(ss, item, ',')) {
    const std::size_t b = item.find_first_not_of(' ');
    if (b == std::string::npos) continue;  // the trailing comma of a 1-tuple
    std::size_t used = 0;
    unsigned long long d = 0;
    try {
      d = std::stoull(item.substr(b), &used);
    } catch (const std::exception&) {
      fail(what, "bad dimension `" + detail::printable(item) + "` in shape " + detail::printable(shape));
    }
    if (item.find_first_not_of(' ', b + used) != std::string::npos || item[b] == '-')
      fail(what, "bad dimension `" + detail::printable(item) + "` in shape " + detail::printable(shape));
    a.shape.push_back(static_cast<std::size_t>(d));
  }
  std::size_t n = 0;
  try {
    n = checked_numel(a.shape);
  } catch (const Error&) {
    fail(what, "shape " + shape + " is too large");
  }
  const std::size_t body = size - start - header_len, item_bytes = item_size(a.type);
  if (n > body / item_bytes || n * item_bytes != body)
    fail(what, "holds " + std::to_string(body) + " data bytes, shape " + umwelt::to_string(a.shape) + " of " +
                   to_string(a.type) + " needs " + std::to_string(n) + " x " + std::to_string(item_bytes));
  a.bytes.assign(p + start + header_len, p + size);
  return a;
}

NpyArray read_npy(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw Error(ErrorCode::io, path + ": cannot open");
  std::ostringstream ss;
  ss << f.rdbuf();
  const std::string bytes = ss.str();
  return parse_npy(bytes.data(), bytes.size(), path);
}

std::vector<float> to_f32(const NpyArray& a) {
  const std::size_t n = a.bytes.size() / item_size(a.type);
  std::vector<float> out(n);
  const unsigned char* p = a.bytes.data();
  for (std::size_t i = 0; i < n; ++i) {
    switch (a.type) {
      case NpyType::f32: std::memcpy(&out[i], p + 4 * i, 4); break;
      case NpyType::i32: { std::int32_t v; std::memcpy(&v, p + 4 * i, 4); out[i] = float(v); break; }
      case NpyType::u32: { std::uint32_t v; std::memcpy(&v, p + 4 * i, 4); out[i] = float(v); break; }
      case NpyType::i64: { std::int64_t v; std::memcpy(&v, p + 8 * i, 8); out[i] = float(v); break; }
      case NpyType::f64: { double v; std::memcpy(&v, p + 8 * i, 8); out[i] = float(v); break; }
      case NpyType::boolean: out[i] = p[i] ? 1.f : 0.f; break;
    }
  }
  return out;
}

void write_npy(const std::string& path, const Shape& shape, const std::vector<float>& values) {
  if (checked_numel(shape) != values.size())
    throw Error(ErrorCode::invalid_argument, path + ": " + std::to_string(values.size()) + " values for shape " +
                                                 umwelt::to_string(shape));
  std::string dims;
  for (std::size_t d : shape) dims += std::to_string(d) + ", ";
  if (shape.size() > 1) dims.resize(dims.size() - 2);  // a 1-tuple keeps its comma: (5,)
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + dims + "), }";
  // Pad with spaces so the data starts at a multiple of 64 bytes, newline last.
  const std::size_t total = (10 + header.size() + 1 + 63) / 64 * 64;
  header.append(total - 10 - header.size() - 1, ' ');
  header += '\n';
  OutputFile file(path);  // all or nothing: a temporary file renamed into place, every write checked
  std::ostream& f = file.stream();
  const unsigned char pre[10] = {0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0, static_cast<unsigned char>(header.size() & 255),
                                 static_cast<unsigned char>(header.size() >> 8)};
  f.write(reinterpret_cast<const char*>(pre), 10);
  f << header;
  f.write(reinterpret_cast<const char*>(values.data()), static_cast<std::streamsize>(values.size() * sizeof(float)));
  file.commit();
}

}  // namespace umwelt::io
