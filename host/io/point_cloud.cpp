// The point-cloud columns, the pieces the readers share, format detection and LZF.
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <limits>
#include <charconv>
#include <cstdio>
#include <memory>

#include "point_cloud_detail.hpp"

namespace umwelt::io {
namespace detail {

Column column_of(std::string_view n) {
  if (n == "x") return c_x;
  if (n == "y") return c_y;
  if (n == "z") return c_z;
  if (n == "intensity" || n == "reflectance" || n == "scalar_intensity" || n == "scalar_Intensity") return c_intensity;
  if (n == "label" || n == "class" || n == "classification") return c_label;
  if (n == "origin_x" || n == "ox") return c_ox;
  if (n == "origin_y" || n == "oy") return c_oy;
  if (n == "origin_z" || n == "oz") return c_oz;
  if (n == "range") return c_range;
  if (n == "return_number") return c_return;
  if (n == "num_returns" || n == "number_of_returns") return c_nreturns;
  if (n == "timestamp" || n == "time" || n == "gps_time") return c_time;
  if (n == "rgb" || n == "rgba") return c_rgb;
  if (n == "red" || n == "r") return c_red;
  if (n == "green" || n == "g") return c_green;
  if (n == "blue" || n == "b") return c_blue;
  return c_none;
}

RowSink::RowSink(PointCloud& cloud, const std::vector<Column>& present, std::size_t reserve, const std::string& what)
    : c_(cloud), what_(what) {
  for (Column c : present)
    if (c != c_none) has_[c] = true;
  if (!has_[c_x] || !has_[c_y] || !has_[c_z]) fail(what, "has no x, y and z fields");
  // An origin needs all three; colour from red/green/blue needs all three.
  const bool origin = has_[c_ox] && has_[c_oy] && has_[c_oz];
  has_[c_ox] = has_[c_oy] = has_[c_oz] = origin;
  const bool channels = has_[c_red] && has_[c_green] && has_[c_blue];
  has_[c_red] = has_[c_green] = has_[c_blue] = channels;
  if (channels) has_[c_rgb] = true;
  // `reserve` is bounded by the caller from the bytes actually present.
  auto res = [&](auto& col, Column c) { if (has_[c]) col.reserve(reserve); };
  res(c_.x, c_x); res(c_.y, c_y); res(c_.z, c_z);
  res(c_.intensity, c_intensity); res(c_.label, c_label);
  res(c_.origin_x, c_ox); res(c_.origin_y, c_oy); res(c_.origin_z, c_oz);
  res(c_.range, c_range); res(c_.return_number, c_return); res(c_.num_returns, c_nreturns);
  res(c_.timestamp, c_time); res(c_.rgb, c_rgb);
}

namespace {
template <class T>
T clamp_to(double v) {
  // Casting an out-of-range or NaN double to an integer is undefined: clamp first.
  if (!(v >= 0)) return 0;
  if (v >= double(std::numeric_limits<T>::max())) return std::numeric_limits<T>::max();
  return static_cast<T>(v);
}
}  // namespace

void RowSink::append() {
  // A point with any non-finite coordinate, its ray origin's included, is dropped
  // and counted: one bad point costs that point, never its frame.
  const bool bad_origin =
      has_[c_ox] && (!std::isfinite(v[c_ox]) || !std::isfinite(v[c_oy]) || !std::isfinite(v[c_oz]));
  if (!std::isfinite(v[c_x]) || !std::isfinite(v[c_y]) || !std::isfinite(v[c_z]) || bad_origin) {
    ++c_.dropped_nonfinite;
    return;
  }
  c_.x.push_back(v[c_x]);
  c_.y.push_back(v[c_y]);
  c_.z.push_back(v[c_z]);
  if (has_[c_intensity]) c_.intensity.push_back(static_cast<float>(v[c_intensity]));
  if (has_[c_label]) c_.label.push_back(clamp_to<std::uint32_t>(v[c_label]));
  if (has_[c_ox]) {
    c_.origin_x.push_back(v[c_ox]);
    c_.origin_y.push_back(v[c_oy]);
    c_.origin_z.push_back(v[c_oz]);
  }
  if (has_[c_range]) c_.range.push_back(static_cast<float>(v[c_range]));
  if (has_[c_return]) c_.return_number.push_back(clamp_to<std::uint8_t>(v[c_return]));
  if (has_[c_nreturns]) c_.num_returns.push_back(clamp_to<std::uint8_t>(v[c_nreturns]));
  if (has_[c_time]) c_.timestamp.push_back(v[c_time]);
  if (has_[c_red]) {
    c_.rgb.push_back(std::uint32_t(clamp_to<std::uint8_t>(v[c_red])) << 16 |
                     std::uint32_t(clamp_to<std::uint8_t>(v[c_green])) << 8 | clamp_to<std::uint8_t>(v[c_blue]));
  } else if (has_[c_rgb]) {
    c_.rgb.push_back(clamp_to<std::uint32_t>(v[c_rgb]) & 0xffffffu);
  }
}

void RowSink::finish() {
  if (c_.dropped_nonfinite)
    c_.warnings.push_back(what_ + ": dropped " + std::to_string(c_.dropped_nonfinite) +
                          " points with NaN or Inf coordinates");
}

std::vector<unsigned char> read_file(const std::string& path) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), std::fclose);
  if (!f) throw Error(ErrorCode::io, path + ": cannot open (" + std::strerror(errno) + ")");
  // Straight into the buffer, sized from the file's length (and grown if it grew).
  std::vector<unsigned char> bytes;
  std::size_t have = 0;
  if (std::fseek(f.get(), 0, SEEK_END) == 0) {
    const long n = std::ftell(f.get());
    if (n > 0) bytes.resize(static_cast<std::size_t>(n));
    std::fseek(f.get(), 0, SEEK_SET);
  }
  for (;;) {
    if (have == bytes.size()) bytes.resize(have + (1 << 16));
    const std::size_t got = std::fread(bytes.data() + have, 1, bytes.size() - have, f.get());
    have += got;
    if (got == 0) break;
  }
  bytes.resize(have);
  if (std::ferror(f.get())) throw Error(ErrorCode::io, path + ": read failed");
  return bytes;
}

std::vector<OutField> out_fields(const PointCloud& c, bool ply) {
  const Scalar xyz = c.coord_type == CoordType::f64 ? Scalar::f64 : Scalar::f32;
  std::vector<OutField> f = {
      {"x", xyz, [](const PointCloud& p, std::size_t i) { return p.x[i]; }},
      {"y", xyz, [](const PointCloud& p, std::size_t i) { return p.y[i]; }},
      {"z", xyz, [](const PointCloud& p, std::size_t i) { return p.z[i]; }},
  };
  if (!c.intensity.empty())
    f.push_back({"intensity", Scalar::f32, [](const PointCloud& p, std::size_t i) { return double(p.intensity[i]); }});
  if (!c.label.empty())
    f.push_back({"label", Scalar::u32, [](const PointCloud& p, std::size_t i) { return double(p.label[i]); }});
  if (c.has_origin()) {
    f.push_back({"origin_x", xyz, [](const PointCloud& p, std::size_t i) { return p.origin_x[i]; }});
    f.push_back({"origin_y", xyz, [](const PointCloud& p, std::size_t i) { return p.origin_y[i]; }});
    f.push_back({"origin_z", xyz, [](const PointCloud& p, std::size_t i) { return p.origin_z[i]; }});
  }
  if (!c.range.empty())
    f.push_back({"range", Scalar::f32, [](const PointCloud& p, std::size_t i) { return double(p.range[i]); }});
  if (!c.return_number.empty())
    f.push_back({"return_number", Scalar::u8, [](const PointCloud& p, std::size_t i) { return double(p.return_number[i]); }});
  if (!c.num_returns.empty())
    f.push_back({"num_returns", Scalar::u8, [](const PointCloud& p, std::size_t i) { return double(p.num_returns[i]); }});
  if (!c.timestamp.empty())
    f.push_back({"timestamp", Scalar::f64, [](const PointCloud& p, std::size_t i) { return p.timestamp[i]; }});
  if (!c.rgb.empty()) {
    if (ply) {
      f.push_back({"red", Scalar::u8, [](const PointCloud& p, std::size_t i) { return double(p.rgb[i] >> 16 & 255); }});
      f.push_back({"green", Scalar::u8, [](const PointCloud& p, std::size_t i) { return double(p.rgb[i] >> 8 & 255); }});
      f.push_back({"blue", Scalar::u8, [](const PointCloud& p, std::size_t i) { return double(p.rgb[i] & 255); }});
    } else {
      f.push_back({"rgb", Scalar::u32, [](const PointCloud& p, std::size_t i) { return double(p.rgb[i] & 0xffffffu); }});
    }
  }
  return f;
}

void store(unsigned char* p, Scalar s, double v, bool swap) {
  unsigned char b[8];
  switch (s) {
    case Scalar::i8: { auto t = static_cast<std::int8_t>(v); std::memcpy(b, &t, 1); break; }
    case Scalar::u8: { auto t = static_cast<std::uint8_t>(v); std::memcpy(b, &t, 1); break; }
    case Scalar::i16: { auto t = static_cast<std::int16_t>(v); std::memcpy(b, &t, 2); break; }
    case Scalar::u16: { auto t = static_cast<std::uint16_t>(v); std::memcpy(b, &t, 2); break; }
    case Scalar::i32: { auto t = static_cast<std::int32_t>(v); std::memcpy(b, &t, 4); break; }
    case Scalar::u32: { auto t = static_cast<std::uint32_t>(v); std::memcpy(b, &t, 4); break; }
    case Scalar::i64: { auto t = static_cast<std::int64_t>(v); std::memcpy(b, &t, 8); break; }
    case Scalar::u64: { auto t = static_cast<std::uint64_t>(v); std::memcpy(b, &t, 8); break; }
    case Scalar::f32: { auto t = static_cast<float>(v); std::memcpy(b, &t, 4); break; }
    case Scalar::f64: std::memcpy(b, &v, 8); break;
  }
  const std::size_t n = scalar_size(s);
  for (std::size_t i = 0; i < n; ++i) p[i] = swap ? b[n - 1 - i] : b[i];
}

std::string format_value(Scalar s, double v) {
  char buf[64];
  if (s == Scalar::f32 || s == Scalar::f64) {
    if (std::isnan(v)) return "nan";
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    std::snprintf(buf, sizeof buf, "%.*g", s == Scalar::f32 ? 9 : 17, v);
  } else {
    std::snprintf(buf, sizeof buf, "%.0f", v);
  }
  return buf;
}

}  // namespace detail

void PointCloud::check_columns(const std::string& what) const {
  const std::size_t n = x.size();
  auto need = [&](std::size_t m, const char* name) {
    if (m != n)
      detail::fail(what, std::string("column ") + name + " has " + std::to_string(m) + " rows, x has " +
                             std::to_string(n));
  };
  auto opt = [&](std::size_t m, const char* name) { if (m != 0) need(m, name); };
  need(y.size(), "y");
  need(z.size(), "z");
  opt(intensity.size(), "intensity");
  opt(label.size(), "label");
  if (has_origin()) {
    need(origin_x.size(), "origin_x");
    need(origin_y.size(), "origin_y");
    need(origin_z.size(), "origin_z");
  } else if (!origin_y.empty() || !origin_z.empty()) {
    detail::fail(what, "origin_y/origin_z without origin_x");
  }
  opt(range.size(), "range");
  opt(return_number.size(), "return_number");
  opt(num_returns.size(), "num_returns");
  opt(timestamp.size(), "timestamp");
  opt(rgb.size(), "rgb");
}

PointCloud read_point_cloud(const std::string& path) {
  const std::string ext = path.size() >= 4 ? path.substr(path.size() - 4) : "";
  auto lower = [](std::string s) {
    for (char& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    return s;
  };
  const std::string e = lower(ext);
  if (e == ".laz") throw Error(ErrorCode::invalid_argument, path + ": compressed LAS is not supported, decompress with laszip");
  const std::vector<unsigned char> bytes = detail::read_file(path);
  auto starts = [&](const char* m) {
    const std::size_t n = std::strlen(m);
    return bytes.size() >= n && std::memcmp(bytes.data(), m, n) == 0;
  };
  if (starts("ply")) return parse_ply(bytes.data(), bytes.size(), path);
  if (starts("LASF")) return parse_las(bytes.data(), bytes.size(), path);
  if (starts("# .PCD") || starts("VERSION") || starts("FIELDS") || e == ".pcd")
    return parse_pcd(bytes.data(), bytes.size(), path);
  if (e == ".ply") return parse_ply(bytes.data(), bytes.size(), path);
  if (e == ".las") return parse_las(bytes.data(), bytes.size(), path);
  throw Error(ErrorCode::invalid_argument, path + ": not a PLY, PCD or LAS file (unknown first bytes and extension)");
}

// LZF (Marc Lehmann's format, as PCL's binary_compressed PCD stores it), written
// here because it is tiny and no Debian library exposes PCL's exact framing
// outside PCL. A stream is a sequence of
//   000LLLLL <L+1 literal bytes>                      a literal run, 1-32 bytes
//   LLLooooo [LLLLLLLL if LLL == 7] oooooooo          a back reference: length
//     (LLL [+ the extra byte]) + 2, distance (ooooo oooooooo) + 1 before the output end.
bool lzf_decompress(const unsigned char* in, std::size_t n, unsigned char* out, std::size_t out_size) {
  std::size_t ip = 0, op = 0;
  while (ip < n) {
    const unsigned ctrl = in[ip++];
    if (ctrl < 32) {
      const std::size_t len = ctrl + 1;
      if (len > n - ip || len > out_size - op) return false;
      std::memcpy(out + op, in + ip, len);
      ip += len;
      op += len;
    } else {
      std::size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= n) return false;
        len += in[ip++];
      }
      if (ip >= n) return false;
      const std::size_t dist = ((ctrl & 31u) << 8 | in[ip++]) + 1;
      len += 2;
      if (dist > op || len > out_size - op) return false;
      if (dist >= len) {
        std::memcpy(out + op, out + op - dist, len);
        op += len;
      } else {  // the reference overlaps the bytes it produces (a run): byte by byte
        for (std::size_t k = 0; k < len; ++k, ++op) out[op] = out[op - dist];
      }
    }
  }
  return op == out_size;
}

std::vector<unsigned char> lzf_compress(const unsigned char* in, std::size_t n) {
  std::vector<unsigned char> out;
  out.reserve(n + n / 32 + 16);
  constexpr std::size_t hash_bits = 14, max_dist = 8192, max_len = 264;
  std::vector<std::size_t> last(std::size_t(1) << hash_bits, SIZE_MAX);  // last position of a 3-byte hash
  std::size_t lit_start = 0, ip = 0;
  auto flush_literals = [&](std::size_t end) {
    while (lit_start < end) {
      const std::size_t len = std::min<std::size_t>(32, end - lit_start);
      out.push_back(static_cast<unsigned char>(len - 1));
      out.insert(out.end(), in + lit_start, in + lit_start + len);
      lit_start += len;
    }
  };
  while (ip + 2 < n) {
    const unsigned h = ((unsigned(in[ip]) << 16 | unsigned(in[ip + 1]) << 8 | in[ip + 2]) * 2654435761u) >> (32 - hash_bits);
    const std::size_t ref = last[h];
    last[h] = ip;
    if (ref != SIZE_MAX && ip - ref <= max_dist && std::memcmp(in + ref, in + ip, 3) == 0) {
      std::size_t len = 3;
      while (len < max_len && ip + len < n && in[ref + len] == in[ip + len]) ++len;
      flush_literals(ip);
      const std::size_t dist = ip - ref - 1, l = len - 2;
      if (l < 7) {
        out.push_back(static_cast<unsigned char>(l << 5 | dist >> 8));
      } else {
        out.push_back(static_cast<unsigned char>(7 << 5 | dist >> 8));
        out.push_back(static_cast<unsigned char>(l - 7));
      }
      out.push_back(static_cast<unsigned char>(dist & 255));
      ip += len;
      lit_start = ip;
    } else {
      ++ip;
    }
  }
  flush_literals(n);
  return out;
}

}  // namespace umwelt::io
