// .npy reading and writing (see npy.hpp).
#include "umwelt/io/npy.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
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

namespace {

// The header of a .npy held in `p[0, size)`: at least its preamble and dict.
NpyHeader parse_header(const unsigned char* p, std::size_t size, const std::string& what) {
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

  NpyHeader h;
  std::string descr = dict_value(header, "descr", what);
  if (descr.size() < 2 || (descr.front() != '\'' && descr.front() != '"')) fail(what, "bad 'descr' " + detail::printable(descr));
  descr = descr.substr(1, descr.size() - 2);
  if (descr == "<f4") h.type = NpyType::f32;
  else if (descr == "<i4") h.type = NpyType::i32;
  else if (descr == "<u4") h.type = NpyType::u32;
  else if (descr == "<i8") h.type = NpyType::i64;
  else if (descr == "<f8") h.type = NpyType::f64;
  else if (descr == "|b1") h.type = NpyType::boolean;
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
    h.shape.push_back(static_cast<std::size_t>(d));
  }
  std::size_t n = 0;
  try {
    n = checked_numel(h.shape);
  } catch (const Error&) {
    fail(what, "shape " + shape + " is too large");
  }
  if (n > SIZE_MAX / item_size(h.type)) fail(what, "shape " + shape + " is too large");
  h.data_offset = start + header_len;
  h.data_bytes = n * item_size(h.type);
  return h;
}

void check_body(const NpyHeader& h, std::size_t body, const std::string& what) {
  if (body != h.data_bytes)
    fail(what, "holds " + std::to_string(body) + " data bytes, shape " + umwelt::to_string(h.shape) + " of " +
                   to_string(h.type) + " needs " + std::to_string(h.data_bytes / item_size(h.type)) + " x " +
                   std::to_string(item_size(h.type)));
}

// An open .npy file: only a regular file (its size is needed before anything is
// read, so /dev/zero or a FIFO is refused instead of read without end).
class NpyFile {
 public:
  explicit NpyFile(const std::string& path) : path_(path) {
    fd_.v = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd_.v < 0) throw Error(ErrorCode::io, path + ": cannot open (" + std::strerror(errno) + ")");
    struct stat st {};
    if (::fstat(fd_.v, &st) != 0) throw Error(ErrorCode::io, path + ": cannot stat (" + std::strerror(errno) + ")");
    if (!S_ISREG(st.st_mode)) fail(path, "not a regular file (a .npy must be a file whose size is known)");
    size_ = static_cast<std::size_t>(st.st_size);
    // The header: the preamble, then the dict its length names (at most 4 GiB, read as needed).
    unsigned char pre[12] = {};
    const std::size_t got = read_some(pre, std::min<std::size_t>(12, size_));
    std::size_t len = got;
    if (got >= 10 && std::memcmp(pre, "\x93NUMPY", 6) == 0) {
      len = pre[6] == 1 ? 10 + (std::size_t(pre[8]) | std::size_t(pre[9]) << 8)
            : got >= 12 ? 12 + (std::size_t(pre[8]) | std::size_t(pre[9]) << 8 | std::size_t(pre[10]) << 16 |
                                std::size_t(pre[11]) << 24)
                        : got;
    }
    std::vector<unsigned char> head(pre, pre + got);
    if (len > got && len <= size_) {
      head.resize(len);
      head.resize(got + read_some(head.data() + got, len - got));
    }
    header_ = parse_header(head.data(), head.size(), path);
    check_body(header_, size_ - header_.data_offset, path);
  }

  const NpyHeader& header() const { return header_; }
  // Reads exactly `n` more bytes into `out`.
  void read_exactly(void* out, std::size_t n) {
    if (read_some(out, n) != n) throw Error(ErrorCode::io, path_ + ": shorter than its header says (it changed?)");
  }

 private:
  std::size_t read_some(void* out, std::size_t n) {
    auto* p = static_cast<unsigned char*>(out);
    std::size_t have = 0;
    while (have < n) {
      const ssize_t r = ::read(fd_.v, p + have, std::min<std::size_t>(n - have, std::size_t(1) << 30));
      if (r < 0 && errno == EINTR) continue;
      if (r < 0) throw Error(ErrorCode::io, path_ + ": read failed (" + std::strerror(errno) + ")");
      if (r == 0) break;
      have += static_cast<std::size_t>(r);
    }
    return have;
  }
  struct Fd {  // closed however the constructor ends
    int v = -1;
    Fd() = default;
    Fd(const Fd&) = delete;
    Fd& operator=(const Fd&) = delete;
    ~Fd() {
      if (v >= 0) ::close(v);
    }
  };
  std::string path_;
  Fd fd_;
  std::size_t size_ = 0;
  NpyHeader header_;
};

// Items [0, n) of type `t` at `p` as floats into `out`.
void convert(NpyType t, const unsigned char* p, std::size_t n, float* out) {
  for (std::size_t i = 0; i < n; ++i) {
    switch (t) {
      case NpyType::f32: std::memcpy(&out[i], p + 4 * i, 4); break;
      case NpyType::i32: { std::int32_t v; std::memcpy(&v, p + 4 * i, 4); out[i] = float(v); break; }
      case NpyType::u32: { std::uint32_t v; std::memcpy(&v, p + 4 * i, 4); out[i] = float(v); break; }
      case NpyType::i64: { std::int64_t v; std::memcpy(&v, p + 8 * i, 8); out[i] = float(v); break; }
      case NpyType::f64: { double v; std::memcpy(&v, p + 8 * i, 8); out[i] = float(v); break; }
      case NpyType::boolean: out[i] = p[i] ? 1.f : 0.f; break;
    }
  }
}

}  // namespace

NpyArray parse_npy(const void* data, std::size_t size, const std::string& what) {
  const auto* p = static_cast<const unsigned char*>(data);
  const NpyHeader h = parse_header(p, size, what);
  check_body(h, size - h.data_offset, what);
  NpyArray a;
  a.type = h.type;
  a.shape = h.shape;
  a.bytes.assign(p + h.data_offset, p + size);
  return a;
}

NpyHeader read_npy_header(const std::string& path) { return NpyFile(path).header(); }

NpyArray read_npy(const std::string& path) {
  NpyFile f(path);
  NpyArray a;
  a.type = f.header().type;
  a.shape = f.header().shape;
  a.bytes.resize(f.header().data_bytes);
  f.read_exactly(a.bytes.data(), a.bytes.size());
  return a;
}

NpyF32 read_npy_f32(const std::string& path) {
  NpyFile f(path);
  const NpyHeader& h = f.header();
  NpyF32 out{h.type, h.shape, std::vector<float>(h.data_bytes / item_size(h.type))};
  if (h.type == NpyType::f32) {
    f.read_exactly(out.values.data(), h.data_bytes);  // straight into the result: one copy of the data
    return out;
  }
  // Other types through a small chunk, so the file's bytes are never held whole.
  const std::size_t item = item_size(h.type), per_chunk = (std::size_t(1) << 20) / item;
  std::vector<unsigned char> chunk(per_chunk * item);
  for (std::size_t i = 0; i < out.values.size(); i += per_chunk) {
    const std::size_t n = std::min(per_chunk, out.values.size() - i);
    f.read_exactly(chunk.data(), n * item);
    convert(h.type, chunk.data(), n, out.values.data() + i);
  }
  return out;
}

std::vector<float> to_f32(const NpyArray& a) {
  std::vector<float> out(a.bytes.size() / item_size(a.type));
  convert(a.type, a.bytes.data(), out.size(), out.data());
  return out;
}

struct NpyWriter::Impl {
  OutputFile file;
  std::string path;
  std::size_t numel = 0, written = 0;
  explicit Impl(const std::string& p) : file(p), path(p) {}
};

NpyWriter::NpyWriter(const std::string& path, const Shape& shape) {
  const std::size_t numel = checked_numel(shape);
  std::string dims;
  for (std::size_t d : shape) dims += std::to_string(d) + ", ";
  if (shape.size() > 1) dims.resize(dims.size() - 2);  // a 1-tuple keeps its comma: (5,)
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + dims + "), }";
  // Pad with spaces so the data starts at a multiple of 64 bytes, newline last.
  const std::size_t total = (10 + header.size() + 1 + 63) / 64 * 64;
  header.append(total - 10 - header.size() - 1, ' ');
  header += '\n';
  impl_ = std::make_unique<Impl>(path);  // a temporary file renamed into place by finish(), every write checked
  impl_->numel = numel;
  const unsigned char pre[10] = {0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0, static_cast<unsigned char>(header.size() & 255),
                                 static_cast<unsigned char>(header.size() >> 8)};
  impl_->file.write(pre, 10);
  impl_->file.write(header);
}

NpyWriter::~NpyWriter() = default;

void NpyWriter::append(const float* values, std::size_t count) {
  if (count > impl_->numel - impl_->written)
    throw Error(ErrorCode::invalid_argument, impl_->path + ": " + std::to_string(impl_->written + count) +
                                                 " values appended for an array of " + std::to_string(impl_->numel));
  impl_->file.write(values, count * sizeof(float));
  impl_->written += count;
}

void NpyWriter::finish() {
  if (impl_->written != impl_->numel)
    throw Error(ErrorCode::invalid_argument, impl_->path + ": " + std::to_string(impl_->written) +
                                                 " values appended for an array of " + std::to_string(impl_->numel));
  impl_->file.commit();
}

void write_npy(const std::string& path, const Shape& shape, const std::vector<float>& values) {
  if (checked_numel(shape) != values.size())
    throw Error(ErrorCode::invalid_argument, path + ": " + std::to_string(values.size()) + " values for shape " +
                                                 umwelt::to_string(shape));
  NpyWriter w(path, shape);
  w.append(values);
  w.finish();
}

}  // namespace umwelt::io
