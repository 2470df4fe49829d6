// PCD point clouds (PCL's format, v0.5-0.7): ascii, binary and binary_compressed.
#include <bit>
#include <charconv>
#include <fstream>

#include "point_cloud_detail.hpp"
#include "umwelt/file.hpp"
#include "printable.hpp"

namespace umwelt::io {
namespace {
using namespace detail;

struct Field {
  std::string name;
  char type = 'F';
  std::size_t size = 4, count = 1, offset = 0;  // offset within a record
  Scalar scalar = Scalar::f32;
  Column col = c_none;
  bool rgb_bits = false;  // a packed colour: its 4 bytes are a u32, whatever TYPE says
};

bool to_size(std::string_view t, std::size_t& v) {
  unsigned long long x = 0;
  auto r = std::from_chars(t.data(), t.data() + t.size(), x);
  if (r.ec != std::errc() || r.ptr != t.data() + t.size()) return false;
  v = static_cast<std::size_t>(x);
  return true;
}

bool scalar_of(char type, std::size_t size, Scalar& s) {
  if (type == 'F' && size == 4) s = Scalar::f32;
  else if (type == 'F' && size == 8) s = Scalar::f64;
  else if (type == 'I' && size == 1) s = Scalar::i8;
  else if (type == 'I' && size == 2) s = Scalar::i16;
  else if (type == 'I' && size == 4) s = Scalar::i32;
  else if (type == 'I' && size == 8) s = Scalar::i64;
  else if (type == 'U' && size == 1) s = Scalar::u8;
  else if (type == 'U' && size == 2) s = Scalar::u16;
  else if (type == 'U' && size == 4) s = Scalar::u32;
  else if (type == 'U' && size == 8) s = Scalar::u64;
  else return false;
  return true;
}

}  // namespace

PointCloud parse_pcd(const void* data, std::size_t size, const std::string& what) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  const char* text = static_cast<const char*>(data);
  std::vector<Field> fields;
  std::size_t width = 0, height = 1, points = 0, at = 0, line_no = 0;
  bool have_points = false, have_width = false, have_size = false, have_type = false;
  std::string data_kind;
  while (data_kind.empty()) {
    if (at >= size) fail(what, "header has no DATA line (truncated, or not a PCD file)");
    std::size_t e = at;
    while (e < size && text[e] != '\n') ++e;
    const std::string_view line(text + at, e - at);
    at = e < size ? e + 1 : size;
    ++line_no;
    const auto tok = split(line);
    const std::string where = "header line " + std::to_string(line_no);
    if (tok.empty() || tok[0][0] == '#') continue;
    const std::string_view key = tok[0];
    const std::size_t nv = tok.size() - 1;
    if (key == "VERSION") continue;
    if (key == "FIELDS" || key == "COLUMNS") {
      fields.clear();
      for (std::size_t k = 1; k < tok.size(); ++k) {
        Field f;
        f.name = std::string(tok[k]);
        fields.push_back(f);
      }
    } else if (key == "SIZE" || key == "TYPE" || key == "COUNT") {
      if (nv != fields.size())
        fail(what, where + ": " + std::string(key) + " has " + std::to_string(nv) + " entries for " +
                       std::to_string(fields.size()) + " FIELDS");
      for (std::size_t k = 0; k < nv; ++k) {
        const std::string_view t = tok[k + 1];
        if (key == "TYPE") {
          if (t.size() != 1 || (t[0] != 'F' && t[0] != 'I' && t[0] != 'U'))
            fail(what, where + ": unknown field type '" + printable(t) + "' of " + printable(fields[k].name));
          fields[k].type = t[0];
        } else {
          std::size_t v = 0;
          if (!to_size(t, v) || v == 0 || v > 1u << 20)
            fail(what, where + ": bad " + std::string(key) + " '" + printable(t) + "' of " + printable(fields[k].name));
          (key == "SIZE" ? fields[k].size : fields[k].count) = v;
        }
      }
      have_size |= key == "SIZE";
      have_type |= key == "TYPE";
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      std::size_t v = 0;
      if (nv != 1 || !to_size(tok[1], v)) fail(what, where + ": bad " + std::string(key));
      if (key == "WIDTH") { width = v; have_width = true; }
      else if (key == "HEIGHT") height = v;
      else { points = v; have_points = true; }
    } else if (key == "VIEWPOINT") {
      continue;
    } else if (key == "DATA") {
      if (nv != 1) fail(what, where + ": bad DATA line");
      data_kind = std::string(tok[1]);
      if (data_kind != "ascii" && data_kind != "binary" && data_kind != "binary_compressed")
        fail(what, where + ": unknown DATA kind '" + printable(data_kind) + "'");
    } else {
      fail(what, where + ": unknown header keyword '" + printable(key) + "'");
    }
  }
  if (fields.empty()) fail(what, "header has no FIELDS");
  if (!have_size || !have_type) fail(what, "header has no SIZE or TYPE line");
  if (!have_width) fail(what, "header has no WIDTH");
  if (height != 0 && width > SIZE_MAX / height) fail(what, "WIDTH x HEIGHT overflows");
  if (!have_points) points = width * height;
  if (points != width * height)
    fail(what, "POINTS " + std::to_string(points) + " != WIDTH x HEIGHT " + std::to_string(width) + " x " +
                   std::to_string(height));

  std::size_t stride = 0;
  std::vector<Column> cols;
  for (Field& f : fields) {
    if (!scalar_of(f.type, f.size, f.scalar))
      fail(what, "field " + printable(f.name) + " has unknown type " + std::string(1, f.type) + std::to_string(f.size));
    f.offset = stride;
    if (f.size * f.count > (SIZE_MAX - stride) / 2) fail(what, "field " + printable(f.name) + " is absurdly large");
    stride += f.size * f.count;
    f.col = f.count == 1 ? column_of(f.name) : c_none;  // arrays (normals, histograms) are skipped
    if ((f.name == "x" || f.name == "y" || f.name == "z") && f.count != 1)
      fail(what, "field " + f.name + " has COUNT " + std::to_string(f.count) + ", expected 1");
    f.rgb_bits = f.col == c_rgb && f.size == 4;
    if (f.rgb_bits) f.scalar = Scalar::u32;
    cols.push_back(f.col);
  }
  const std::size_t n = points;
  const std::size_t body = size - at;
  PointCloud cloud;
  for (const Field& f : fields)
    if (f.name == "x") cloud.coord_type = f.scalar == Scalar::f64 ? CoordType::f64 : CoordType::f32;

  if (data_kind == "ascii") {
    std::size_t values = 0;
    for (const Field& f : fields) values += f.count;
    RowSink sink(cloud, cols, std::min(n, body / (2 * values)), what);
    std::size_t i = 0;
    while (i < n) {
      if (at >= size)
        fail(what, "truncated: header says " + std::to_string(n) + " points, the file has " + std::to_string(i));
      std::size_t e = at;
      while (e < size && text[e] != '\n') ++e;
      const auto tok = split(std::string_view(text + at, e - at));
      at = e < size ? e + 1 : size;
      ++line_no;
      if (tok.empty()) continue;
      if (tok.size() != values)
        fail(what, "line " + std::to_string(line_no) + " (point " + std::to_string(i) + ") has " +
                       std::to_string(tok.size()) + " values, the header declares " + std::to_string(values));
      std::size_t t = 0;
      for (const Field& f : fields) {
        if (f.col != c_none) {
          double& v = sink.v[f.col];
          const std::string_view s = tok[t];
          std::size_t u = 0;
          // PCL writes a packed colour as its u32 in ascii; a float spelling is its bit pattern.
          if (f.rgb_bits && to_size(s, u)) {
            v = double(u & 0xffffffffu);
          } else if (!parse_number(s, v)) {
            fail(what, "line " + std::to_string(line_no) + " (point " + std::to_string(i) + "): '" + printable(s) +
                           "' is not a number");
          } else if (f.rgb_bits) {
            const float fv = static_cast<float>(v);
            v = std::isnan(fv) ? 0 : double(std::bit_cast<std::uint32_t>(fv));
          } else if (f.scalar == Scalar::f32) {
            v = double(static_cast<float>(v));  // a float field holds a float, as in a binary file
          }
        }
        t += f.count;
      }
      sink.append();
      ++i;
    }
    sink.finish();
    return cloud;
  }

  std::vector<unsigned char> unpacked;
  const unsigned char* rec = bytes + at;
  bool soa = false;  // binary_compressed stores each field for all points in turn
  if (data_kind == "binary") {
    if (n > body / stride)
      fail(what, "header says " + std::to_string(n) + " points of " + std::to_string(stride) + " bytes from byte " +
                     std::to_string(at) + ", the file has " + std::to_string(body) + " bytes there (truncated?)");
    if (body > n * stride)
      cloud.warnings.push_back(what + ": " + std::to_string(body - n * stride) + " bytes after the last point ignored");
  } else {
    if (body < 8) fail(what, "binary_compressed: truncated before the sizes at byte " + std::to_string(at));
    const bool big = std::endian::native == std::endian::big;
    const auto packed = static_cast<std::size_t>(load(bytes + at, Scalar::u32, big));
    const auto plain = static_cast<std::size_t>(load(bytes + at + 4, Scalar::u32, big));
    if (packed > body - 8)
      fail(what, "binary_compressed: " + std::to_string(packed) + " compressed bytes declared at byte " +
                     std::to_string(at) + ", the file has " + std::to_string(body - 8));
    if (n > SIZE_MAX / stride || plain != n * stride)
      fail(what, "binary_compressed: uncompressed size " + std::to_string(plain) + " != " + std::to_string(n) +
                     " points x " + std::to_string(stride) + " bytes");
    // LZF expands at most ~90x: a larger claim is refused before allocating.
    if (plain / 100 > packed) fail(what, "binary_compressed: uncompressed size " + std::to_string(plain) + " is absurd for " +
                                             std::to_string(packed) + " compressed bytes");
    unpacked.resize(plain);
    if (plain && !lzf_decompress(bytes + at + 8, packed, unpacked.data(), plain))
      fail(what, "binary_compressed: corrupt LZF data at byte " + std::to_string(at + 8));
    rec = unpacked.data();
    soa = true;
  }
  RowSink sink(cloud, cols, n, what);
  struct Use { std::size_t off, step; Scalar type; Column col; };
  std::vector<Use> uses;
  for (const Field& f : fields)
    if (f.col != c_none)
      uses.push_back({soa ? f.offset * n : f.offset, soa ? f.size * f.count : stride, f.scalar, f.col});
  const bool swap = std::endian::native == std::endian::big;  // PCD binary is little-endian in practice
  for (std::size_t i = 0; i < n; ++i) {
    for (const Use& u : uses) sink.v[u.col] = load(rec + u.off + i * u.step, u.type, swap);
    sink.append();
  }
  sink.finish();
  return cloud;
}

void write_pcd(const std::string& path, const PointCloud& cloud, PcdFormat format) {
  cloud.check_columns(path);
  const auto fields = out_fields(cloud, false);
  auto type_char = [](const OutField& f) {
    if (f.name == "rgb") return 'U';  // what PCL's writer declares for its packed colour
    return f.type == Scalar::f32 || f.type == Scalar::f64 ? 'F'
           : (f.type == Scalar::i8 || f.type == Scalar::i16 || f.type == Scalar::i32 || f.type == Scalar::i64) ? 'I'
                                                                                                                  : 'U';
  };
  std::string h = "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS";
  for (const auto& f : fields) (h += ' ') += f.name;
  h += "\nSIZE";
  for (const auto& f : fields) (h += ' ') += static_cast<char>('0' + scalar_size(f.type));
  h += "\nTYPE";
  for (const auto& f : fields) (h += ' ') += type_char(f);
  h += "\nCOUNT";
  for (std::size_t k = 0; k < fields.size(); ++k) h += " 1";
  const std::size_t n = cloud.size();
  h += "\nWIDTH " + std::to_string(n) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(n) + "\nDATA ";
  h += format == PcdFormat::ascii ? "ascii\n" : format == PcdFormat::binary ? "binary\n" : "binary_compressed\n";
  OutputFile file(path);  // all or nothing: a temporary file renamed into place, every write checked
  std::ostream& out = file.stream();
  out << h;
  std::size_t stride = 0;
  for (const auto& f : fields) stride += scalar_size(f.type);
  const bool swap = std::endian::native == std::endian::big;
  if (format == PcdFormat::ascii) {
    std::string l;
    for (std::size_t i = 0; i < n; ++i) {
      l.clear();
      for (std::size_t k = 0; k < fields.size(); ++k) {
        if (k) l += ' ';
        l += format_value(fields[k].type, fields[k].get(cloud, i));
      }
      l += '\n';
      out << l;
    }
  } else if (format == PcdFormat::binary) {
    std::vector<unsigned char> buf;
    for (std::size_t i0 = 0; i0 < n; i0 += 65536) {
      const std::size_t m = std::min<std::size_t>(65536, n - i0);
      buf.resize(m * stride);
      unsigned char* p = buf.data();
      for (std::size_t i = i0; i < i0 + m; ++i)
        for (const auto& f : fields) {
          store(p, f.type, f.get(cloud, i), swap);
          p += scalar_size(f.type);
        }
      out.write(reinterpret_cast<const char*>(buf.data()), static_cast<std::streamsize>(buf.size()));
    }
  } else {
    if (n > 0xffffffffu / std::max<std::size_t>(stride, 1))
      throw Error(ErrorCode::invalid_argument, path + ": too many points for binary_compressed (sizes are 32-bit)");
    std::vector<unsigned char> soa(n * stride);
    std::size_t off = 0;
    for (const auto& f : fields) {
      const std::size_t s = scalar_size(f.type);
      for (std::size_t i = 0; i < n; ++i) store(soa.data() + off + i * s, f.type, f.get(cloud, i), swap);
      off += s * n;
    }
    const auto packed = lzf_compress(soa.data(), soa.size());
    unsigned char sizes[8];
    store(sizes, Scalar::u32, double(packed.size()), swap);
    store(sizes + 4, Scalar::u32, double(soa.size()), swap);
    out.write(reinterpret_cast<const char*>(sizes), 8);
    out.write(reinterpret_cast<const char*>(packed.data()), static_cast<std::streamsize>(packed.size()));
  }
  file.commit();
}

}  // namespace umwelt::io
