// LAS 1.2-1.4 point clouds, point formats 0-3 and 6-8, uncompressed. Written by
// hand: the format is a fixed little-endian header and fixed records, and
// Debian's liblas is unmaintained (no 1.4) while PDAL is a large dependency for this.
#include <cmath>
#include <fstream>

#include "point_cloud_detail.hpp"
#include "umwelt/file.hpp"

namespace umwelt::io {
namespace {
using namespace detail;

// Little-endian fields of a byte buffer; `at` is checked by the caller.
template <class T>
T get(const unsigned char* p, std::size_t at) {
  T v;
  std::memcpy(&v, p + at, sizeof v);  // LAS is little-endian, as are the machines we target
  return v;
}
template <class T>
void put(std::vector<unsigned char>& b, std::size_t at, T v) {
  std::memcpy(b.data() + at, &v, sizeof v);
}

std::size_t base_record_length(int format) {
  switch (format) {
    case 0: return 20;
    case 1: return 28;
    case 2: return 26;
    case 3: return 34;
    case 6: return 30;
    case 7: return 36;
    case 8: return 38;
    default: return 0;
  }
}

}  // namespace

PointCloud parse_las(const void* data, std::size_t size, const std::string& what) {
  const auto* b = static_cast<const unsigned char*>(data);
  if (size < 4 || std::memcmp(b, "LASF", 4) != 0) fail(what, "not a LAS file (no LASF signature)");
  if (size < 227) fail(what, "truncated: LAS header needs 227 bytes, the file has " + std::to_string(size));
  const int major = b[24], minor = b[25];
  if (major != 1 || minor < 2 || minor > 4)
    fail(what, "LAS version " + std::to_string(major) + "." + std::to_string(minor) + " is not supported (1.2-1.4)");
  const std::size_t header_size = get<std::uint16_t>(b, 94);
  const std::size_t offset = get<std::uint32_t>(b, 96);
  const int format_byte = b[104];
  // LASzip marks compressed point data by setting bit 7 (and 6) of the format id.
  if (format_byte & 0xC0) fail(what, "compressed LAS is not supported, decompress with laszip");
  const int format = format_byte;
  const std::size_t record = get<std::uint16_t>(b, 105);
  std::size_t n = get<std::uint32_t>(b, 107);
  if (minor == 4) {
    if (size < 375 || header_size < 375) fail(what, "truncated: a LAS 1.4 header needs 375 bytes");
    const std::uint64_t n64 = get<std::uint64_t>(b, 247);
    if (n64 != 0 || format >= 6) {
      if (n64 > SIZE_MAX) fail(what, "absurd point count " + std::to_string(n64));
      n = static_cast<std::size_t>(n64);
    }
  }
  const std::size_t base = base_record_length(format);
  if (base == 0)
    fail(what, "LAS point format " + std::to_string(format) + " is not supported (0-3, 6-8)");
  if (record < base)
    fail(what, "point record length " + std::to_string(record) + " is shorter than format " + std::to_string(format) +
                   "'s " + std::to_string(base) + " bytes");
  if (header_size < 227 || offset < header_size || offset > size)
    fail(what, "offset to point data " + std::to_string(offset) + " is outside the file (header " +
                   std::to_string(header_size) + " bytes, file " + std::to_string(size) + ")");
  if (n > (size - offset) / record)
    fail(what, "header says " + std::to_string(n) + " points of " + std::to_string(record) + " bytes from byte " +
                   std::to_string(offset) + ", the file has " + std::to_string(size - offset) + " bytes there (truncated?)");
  double scale[3], off[3];
  for (int k = 0; k < 3; ++k) {
    scale[k] = get<double>(b, 131 + 8 * k);
    off[k] = get<double>(b, 155 + 8 * k);
    if (!std::isfinite(scale[k]) || scale[k] == 0 || !std::isfinite(off[k]))
      fail(what, "bad scale/offset in the header (scale " + std::to_string(scale[k]) + ", offset " +
                     std::to_string(off[k]) + ")");
  }
  const bool legacy = format < 6;
  const bool has_time = format == 1 || format == 3 || format >= 6;
  const bool has_rgb = format == 2 || format == 3 || format >= 7;
  const std::size_t time_at = legacy ? 20 : 22;
  const std::size_t rgb_at = format == 2 ? 20 : format == 3 ? 28 : 30;

  PointCloud cloud;
  cloud.coord_type = CoordType::f64;
  std::vector<Column> cols = {c_x, c_y, c_z, c_intensity, c_label, c_return, c_nreturns};
  if (has_time) cols.push_back(c_time);
  if (has_rgb) cols.push_back(c_rgb);
  RowSink sink(cloud, cols, n, what);
  const unsigned char* p = b + offset;
  for (std::size_t i = 0; i < n; ++i, p += record) {
    sink.v[c_x] = get<std::int32_t>(p, 0) * scale[0] + off[0];
    sink.v[c_y] = get<std::int32_t>(p, 4) * scale[1] + off[1];
    sink.v[c_z] = get<std::int32_t>(p, 8) * scale[2] + off[2];
    sink.v[c_intensity] = get<std::uint16_t>(p, 12);
    if (legacy) {
      sink.v[c_return] = p[14] & 7;
      sink.v[c_nreturns] = p[14] >> 3 & 7;
      sink.v[c_label] = p[15] & 31;
    } else {
      sink.v[c_return] = p[14] & 15;
      sink.v[c_nreturns] = p[14] >> 4;
      sink.v[c_label] = p[16];
    }
    if (has_time) sink.v[c_time] = get<double>(p, time_at);
    if (has_rgb)  // 16 bits per channel in LAS; the top 8 bits here
      sink.v[c_rgb] = double(std::uint32_t(get<std::uint16_t>(p, rgb_at) >> 8) << 16 |
                             std::uint32_t(get<std::uint16_t>(p, rgb_at + 2) >> 8) << 8 |
                             std::uint32_t(get<std::uint16_t>(p, rgb_at + 4) >> 8));
    sink.append();
  }
  sink.finish();
  return cloud;
}

void write_las(const std::string& path, const PointCloud& cloud, const LasOptions& options) {
  cloud.check_columns(path);
  auto bad = [&](const std::string& why) { throw Error(ErrorCode::invalid_argument, path + ": " + why); };
  if (options.minor_version != 2 && options.minor_version != 4) bad("write_las writes LAS 1.2 or 1.4");
  if (!(options.scale > 0) || !std::isfinite(options.scale)) bad("LAS scale must be positive");
  const bool v14 = options.minor_version == 4;
  const bool time = !cloud.timestamp.empty(), rgb = !cloud.rgb.empty();
  const int format = v14 ? (rgb ? 7 : 6) : (rgb ? (time ? 3 : 2) : (time ? 1 : 0));
  const std::size_t record = base_record_length(format), header = v14 ? 375 : 227, n = cloud.size();
  if (!v14 && n > 0xffffffffu) bad("too many points for LAS 1.2 (use 1.4)");

  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  const std::vector<double>* col[3] = {&cloud.x, &cloud.y, &cloud.z};
  for (int k = 0; k < 3; ++k)
    if (n) {
      lo[k] = hi[k] = (*col[k])[0];
      for (double v : *col[k]) {
        if (!std::isfinite(v)) bad("NaN or Inf coordinate cannot be written to LAS");
        lo[k] = std::min(lo[k], v);
        hi[k] = std::max(hi[k], v);
      }
    }
  double offset[3];
  for (int k = 0; k < 3; ++k) {
    offset[k] = std::floor(lo[k]);
    if ((hi[k] - offset[k]) / options.scale > 2147483647.0)
      bad("the extent does not fit 32-bit LAS integers at scale " + std::to_string(options.scale));
  }

  std::vector<unsigned char> h(header, 0);
  std::memcpy(h.data(), "LASF", 4);
  h[24] = 1;
  h[25] = static_cast<unsigned char>(options.minor_version);
  std::memcpy(h.data() + 26, "umwelt", 6);   // system identifier
  std::memcpy(h.data() + 58, "umwelt", 6);   // generating software
  put<std::uint16_t>(h, 94, static_cast<std::uint16_t>(header));
  put<std::uint32_t>(h, 96, static_cast<std::uint32_t>(header));
  h[104] = static_cast<unsigned char>(format);
  put<std::uint16_t>(h, 105, static_cast<std::uint16_t>(record));
  std::uint64_t by_return[15] = {};
  for (std::size_t i = 0; i < cloud.return_number.size(); ++i) {
    const int r = cloud.return_number[i];
    if (r >= 1 && r <= 15) ++by_return[r - 1];
  }
  if (cloud.return_number.empty()) by_return[0] = n;
  if (format < 6) {  // 1.4 with formats 6+ leaves the legacy counts zero
    put<std::uint32_t>(h, 107, static_cast<std::uint32_t>(n));
    for (int r = 0; r < 5; ++r) put<std::uint32_t>(h, 111 + 4 * r, static_cast<std::uint32_t>(by_return[r]));
  }
  for (int k = 0; k < 3; ++k) {
    put<double>(h, 131 + 8 * k, options.scale);
    put<double>(h, 155 + 8 * k, offset[k]);
    put<double>(h, 179 + 16 * k, hi[k]);
    put<double>(h, 187 + 16 * k, lo[k]);
  }
  if (v14) {
    put<std::uint16_t>(h, 6, 16);  // global encoding: WKT CRS bit, required for formats 6+
    put<std::uint64_t>(h, 247, n);
    for (int r = 0; r < 15; ++r) put<std::uint64_t>(h, 255 + 8 * r, by_return[r]);
  }

  OutputFile file(path);  // all or nothing: a temporary file renamed into place, every write checked
  std::ostream& out = file.stream();
  out.write(reinterpret_cast<const char*>(h.data()), static_cast<std::streamsize>(h.size()));
  std::vector<unsigned char> buf;
  const bool legacy = format < 6;
  for (std::size_t i0 = 0; i0 < n; i0 += 65536) {
    const std::size_t m = std::min<std::size_t>(65536, n - i0);
    buf.assign(m * record, 0);
    for (std::size_t i = i0; i < i0 + m; ++i) {
      unsigned char* p = buf.data() + (i - i0) * record;
      const std::int32_t xi = static_cast<std::int32_t>(std::llround((cloud.x[i] - offset[0]) / options.scale));
      const std::int32_t yi = static_cast<std::int32_t>(std::llround((cloud.y[i] - offset[1]) / options.scale));
      const std::int32_t zi = static_cast<std::int32_t>(std::llround((cloud.z[i] - offset[2]) / options.scale));
      std::memcpy(p, &xi, 4);
      std::memcpy(p + 4, &yi, 4);
      std::memcpy(p + 8, &zi, 4);
      const float in = cloud.intensity.empty() ? 0.f : cloud.intensity[i];
      const auto iv = static_cast<std::uint16_t>(std::lround(std::clamp(in, 0.f, 65535.f)));
      std::memcpy(p + 12, &iv, 2);
      const int maxr = legacy ? 7 : 15;
      const int r = cloud.return_number.empty() ? 1 : std::clamp<int>(cloud.return_number[i], 0, maxr);
      const int nr = cloud.num_returns.empty() ? 1 : std::clamp<int>(cloud.num_returns[i], 0, maxr);
      const unsigned lab = cloud.label.empty() ? 0 : std::min<std::uint32_t>(cloud.label[i], legacy ? 31 : 255);
      if (legacy) {
        p[14] = static_cast<unsigned char>(r | nr << 3);
        p[15] = static_cast<unsigned char>(lab);
      } else {
        p[14] = static_cast<unsigned char>(r | nr << 4);
        p[16] = static_cast<unsigned char>(lab);
      }
      if (time) std::memcpy(p + (legacy ? 20 : 22), &cloud.timestamp[i], 8);
      if (rgb) {
        const std::size_t at = format == 2 ? 20 : format == 3 ? 28 : 30;
        const std::uint32_t c = cloud.rgb[i];
        // 8 -> 16 bits as v * 257, so that the top byte reads back as v.
        const std::uint16_t ch[3] = {static_cast<std::uint16_t>((c >> 16 & 255) * 257),
                                     static_cast<std::uint16_t>((c >> 8 & 255) * 257),
                                     static_cast<std::uint16_t>((c & 255) * 257)};
        std::memcpy(p + at, ch, 6);
      }
    }
    out.write(reinterpret_cast<const char*>(buf.data()), static_cast<std::streamsize>(buf.size()));
  }
  file.commit();
}

}  // namespace umwelt::io
