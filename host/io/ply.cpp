// PLY point clouds: the "vertex" element, ascii or binary either endian.
// Other elements (faces, ...) before and after the vertices are walked and
// checked to the end of the file (a malformed face is an error, not ignored),
// their values not kept.
#include <bit>
#include <charconv>
#include <fstream>

#include <cmath>

#include "point_cloud_detail.hpp"
#include "umwelt/file.hpp"
#include "printable.hpp"

namespace umwelt::io {
namespace {
using namespace detail;

bool scalar_of(std::string_view t, Scalar& s) {
  if (t == "char" || t == "int8") s = Scalar::i8;
  else if (t == "uchar" || t == "uint8") s = Scalar::u8;
  else if (t == "short" || t == "int16") s = Scalar::i16;
  else if (t == "ushort" || t == "uint16") s = Scalar::u16;
  else if (t == "int" || t == "int32") s = Scalar::i32;
  else if (t == "uint" || t == "uint32") s = Scalar::u32;
  else if (t == "float" || t == "float32") s = Scalar::f32;
  else if (t == "double" || t == "float64") s = Scalar::f64;
  else return false;
  return true;
}

struct Property {
  std::string name;
  Scalar type = Scalar::f32;
  bool list = false;
  Scalar count_type = Scalar::u8;
};
struct Element {
  std::string name;
  std::size_t count = 0;
  std::vector<Property> props;
};

// Text cursor for the ascii body: one line at a time, with its number for errors.
struct Lines {
  const char* p;
  std::size_t n, at = 0, line_no;
  bool next(std::string_view& line) {
    if (at >= n) return false;
    std::size_t e = at;
    while (e < n && p[e] != '\n') ++e;
    line = std::string_view(p + at, e - at);
    at = e < n ? e + 1 : n;
    ++line_no;
    return true;
  }
};

// Walks one binary element other than the vertices, checking every list count
// against the bytes left; returns the position after the element.
std::size_t skip_binary(const Element& el, const unsigned char* bytes, std::size_t size, std::size_t pos, bool swap,
                        const std::string& what) {
  // Fixed-size items in one step (an item of no properties would otherwise loop for its count).
  std::size_t item = 0;
  bool lists = false;
  for (const Property& p : el.props) {
    item += scalar_size(p.type);
    lists |= p.list;
  }
  const std::string name = printable(el.name);
  if (!lists) {
    if (item && el.count > (size - pos) / item)
      fail(what, "truncated in element " + name + ": " + std::to_string(el.count) + " items of " + std::to_string(item) +
                     " bytes from byte " + std::to_string(pos));
    return pos + item * el.count;
  }
  // Every item takes at least one byte (its first count), so this ends with the file.
  for (std::size_t i = 0; i < el.count; ++i) {
    for (const Property& p : el.props) {
      const std::size_t cs = scalar_size(p.list ? p.count_type : p.type);
      if (cs > size - pos)
        fail(what, "truncated in element " + name + " " + std::to_string(i) + " at byte " + std::to_string(pos));
      if (!p.list) {
        pos += cs;
        continue;
      }
      const double cnt = load(bytes + pos, p.count_type, swap);
      if (cnt < 0)
        fail(what, "list '" + printable(p.name) + "' in element " + name + " " + std::to_string(i) + " at byte " +
                       std::to_string(pos) + " has a negative count (" + format_value(p.count_type, cnt) + ")");
      pos += cs;
      const std::size_t is = scalar_size(p.type);
      if (cnt > double((size - pos) / is))
        fail(what, "list in element " + name + " " + std::to_string(i) + " at byte " + std::to_string(pos) +
                       " runs past the end of the file");
      pos += static_cast<std::size_t>(cnt) * is;
    }
  }
  return pos;
}

// Checks one ascii line of an element other than the vertices: a number per
// property, a list as a count (a whole number >= 0) followed by that many numbers.
void check_ascii_item(const Element& el, std::size_t i, std::string_view line, std::size_t line_no,
                      const std::string& what) {
  const auto tok = split(line);
  const std::string at = "line " + std::to_string(line_no) + " (" + printable(el.name) + " " + std::to_string(i) + ")";
  std::size_t k = 0;
  double v = 0;
  for (const Property& p : el.props) {
    if (k == tok.size()) fail(what, at + " ends before property '" + printable(p.name) + "'");
    if (!parse_number(tok[k], v)) fail(what, at + ": '" + printable(tok[k]) + "' is not a number");
    ++k;
    if (!p.list) continue;
    if (v < 0) fail(what, at + ": list '" + printable(p.name) + "' has a negative count (" + printable(tok[k - 1]) + ")");
    if (v != std::floor(v))
      fail(what, at + ": list '" + printable(p.name) + "' has count '" + printable(tok[k - 1]) + "', not a whole number");
    if (v > double(tok.size() - k))
      fail(what, at + ": list '" + printable(p.name) + "' has count " + printable(tok[k - 1]) + ", the line has " +
                     std::to_string(tok.size() - k) + " values after it");
    for (const std::size_t end = k + static_cast<std::size_t>(v); k < end; ++k)
      if (!parse_number(tok[k], v)) fail(what, at + ": '" + printable(tok[k]) + "' is not a number");
  }
  if (k != tok.size())
    fail(what, at + " has " + std::to_string(tok.size()) + " values, the header declares " + std::to_string(k));
}

}  // namespace

PointCloud parse_ply(const void* data, std::size_t size, const std::string& what) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  const char* text = static_cast<const char*>(data);
  if (size < 4 || std::memcmp(text, "ply", 3) != 0 || (text[3] != '\n' && text[3] != '\r'))
    fail(what, "not a PLY file (no 'ply' magic line)");

  // Header: lines up to end_header.
  Lines hdr{text, size, 0, 0};
  std::string_view line;
  hdr.next(line);
  std::string format;
  std::vector<Element> elements;
  bool ended = false;
  while (hdr.next(line)) {
    const auto tok = split(line);
    const std::string at = "header line " + std::to_string(hdr.line_no);
    if (tok.empty() || tok[0] == "comment" || tok[0] == "obj_info") continue;
    if (tok[0] == "end_header") {
      ended = true;
      break;
    }
    if (tok[0] == "format") {
      if (tok.size() != 3) fail(what, at + ": bad format line");
      format = std::string(tok[1]);
      if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian")
        fail(what, at + ": unknown format '" + printable(format) + "'");
    } else if (tok[0] == "element") {
      if (tok.size() != 3) fail(what, at + ": bad element line");
      unsigned long long n = 0;
      auto r = std::from_chars(tok[2].data(), tok[2].data() + tok[2].size(), n);
      if (r.ec != std::errc() || r.ptr != tok[2].data() + tok[2].size())
        fail(what, at + ": bad count '" + printable(tok[2]) + "' of element " + printable(tok[1]));
      elements.push_back({std::string(tok[1]), static_cast<std::size_t>(n), {}});
    } else if (tok[0] == "property") {
      if (elements.empty()) fail(what, at + ": property before any element");
      Property p;
      if (tok.size() == 5 && tok[1] == "list") {
        p.list = true;
        if (!scalar_of(tok[2], p.count_type) || !scalar_of(tok[3], p.type))
          fail(what, at + ": unknown list property type '" + printable(tok[2]) + " " + printable(tok[3]) + "'");
        if (p.count_type == Scalar::f32 || p.count_type == Scalar::f64)
          fail(what, at + ": list count type must be an integer");
        p.name = std::string(tok[4]);
      } else if (tok.size() == 3) {
        if (!scalar_of(tok[1], p.type)) fail(what, at + ": unknown property type '" + printable(tok[1]) + "'");
        p.name = std::string(tok[2]);
      } else {
        fail(what, at + ": bad property line");
      }
      elements.back().props.push_back(p);
    } else {
      fail(what, at + ": unknown header keyword '" + printable(tok[0]) + "'");
    }
  }
  if (!ended) fail(what, "header has no end_header (truncated?)");
  if (format.empty()) fail(what, "header has no format line");
  const bool ascii = format == "ascii";
  const bool swap = !ascii && ((format == "binary_big_endian") != (std::endian::native == std::endian::big));

  std::size_t vi = 0;
  while (vi < elements.size() && elements[vi].name != "vertex") ++vi;
  if (vi == elements.size()) fail(what, "has no vertex element");
  const Element& vertex = elements[vi];
  std::vector<Column> cols;
  std::vector<std::size_t> offsets;
  std::size_t stride = 0;
  for (const Property& p : vertex.props) {
    if (p.list) fail(what, "vertex property '" + printable(p.name) + "' is a list (not supported)");
    cols.push_back(column_of(p.name));
    offsets.push_back(stride);
    stride += scalar_size(p.type);
  }

  PointCloud cloud;
  for (const Property& p : vertex.props)
    if (p.name == "x") cloud.coord_type = p.type == Scalar::f64 ? CoordType::f64 : CoordType::f32;
  std::size_t pos = hdr.at;  // first body byte
  const std::size_t n = vertex.count;
  if (!ascii) {
    // Every element in file order: the vertices read, the others walked and checked.
    for (std::size_t e = 0; e < elements.size(); ++e) {
      if (e != vi) {
        pos = skip_binary(elements[e], bytes, size, pos, swap, what);
        continue;
      }
      if (stride == 0 || n > (size - pos) / stride)
        fail(what, "header says " + std::to_string(n) + " vertices of " + std::to_string(stride) + " bytes from byte " +
                       std::to_string(pos) + ", the file has " + std::to_string(size - pos) + " bytes there (truncated?)");
      RowSink sink(cloud, cols, n, what);
      // The fields that land in a column; the rest are skipped by the stride.
      struct Use { std::size_t off; Scalar type; Column col; };
      std::vector<Use> uses;
      for (std::size_t k = 0; k < cols.size(); ++k)
        if (cols[k] != c_none) uses.push_back({offsets[k], vertex.props[k].type, cols[k]});
      const unsigned char* rec = bytes + pos;
      for (std::size_t i = 0; i < n; ++i, rec += stride) {
        for (const Use& u : uses) sink.v[u.col] = load(rec + u.off, u.type, swap);
        sink.append();
      }
      sink.finish();
      pos += n * stride;
    }
    if (pos < size)
      cloud.warnings.push_back(what + ": " + std::to_string(size - pos) + " bytes after the last " +
                               (vi + 1 == elements.size() ? std::string("vertex") : "element (" + printable(elements.back().name) + ")") +
                               " ignored");
    return cloud;
  }

  // ascii: one element item per line, every element in file order, each checked.
  Lines body{text + pos, size - pos, 0, hdr.line_no};
  auto next_data_line = [&](std::string_view& l) {
    while (body.next(l))
      if (!split(l).empty()) return true;
    return false;
  };
  for (std::size_t e = 0; e < elements.size(); ++e) {
    const Element& el = elements[e];
    if (e != vi) {
      if (el.props.empty()) continue;  // an item of no properties has no line
      for (std::size_t i = 0; i < el.count; ++i) {
        if (!next_data_line(line))
          fail(what, "truncated: element " + printable(el.name) + " " + std::to_string(i) + " missing");
        check_ascii_item(el, i, line, body.line_no, what);
      }
      continue;
    }
    // Each value takes at least two characters: bounds the reservation by the bytes present.
    RowSink sink(cloud, cols, std::min(n, (size - pos) / (2 * std::max<std::size_t>(1, cols.size()))), what);
    for (std::size_t i = 0; i < n; ++i) {
      if (!next_data_line(line))
        fail(what, "truncated: header says " + std::to_string(n) + " vertices, the file has " + std::to_string(i));
      const auto tok = split(line);
      if (tok.size() != cols.size())
        fail(what, "line " + std::to_string(body.line_no) + " (vertex " + std::to_string(i) + ") has " +
                       std::to_string(tok.size()) + " values, the header declares " + std::to_string(cols.size()));
      for (std::size_t k = 0; k < cols.size(); ++k) {
        if (cols[k] == c_none) continue;
        if (!parse_number(tok[k], sink.v[cols[k]]))
          fail(what, "line " + std::to_string(body.line_no) + " (vertex " + std::to_string(i) + "): '" +
                         printable(tok[k]) + "' is not a number");
        // A float property holds a float: the text rounds to it, as a binary file would.
        if (vertex.props[k].type == Scalar::f32) sink.v[cols[k]] = double(static_cast<float>(sink.v[cols[k]]));
      }
      sink.append();
    }
    sink.finish();
  }
  std::size_t extra = 0;
  while (next_data_line(line)) ++extra;
  if (extra)
    cloud.warnings.push_back(what + ": " + std::to_string(extra) + " lines after the last element ignored");
  return cloud;
}

void write_ply(const std::string& path, const PointCloud& cloud, PlyFormat format) {
  cloud.check_columns(path);
  const auto fields = out_fields(cloud, true);
  std::string h = "ply\nformat ";
  h += format == PlyFormat::ascii ? "ascii" : format == PlyFormat::binary_little_endian ? "binary_little_endian"
                                                                                          : "binary_big_endian";
  h += " 1.0\ncomment written by umwelt\nelement vertex " + std::to_string(cloud.size()) + "\n";
  static const char* names[] = {"char", "uchar", "short", "ushort", "int", "uint", "int64", "uint64", "float", "double"};
  for (const auto& f : fields) h += std::string("property ") + names[int(f.type)] + " " + f.name + "\n";
  h += "end_header\n";
  OutputFile file(path);  // all or nothing: a temporary file renamed into place, every write checked
  std::ostream& out = file.stream();
  out << h;
  const std::size_t n = cloud.size();
  if (format == PlyFormat::ascii) {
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
  } else {
    const bool swap = (format == PlyFormat::binary_big_endian) != (std::endian::native == std::endian::big);
    std::size_t stride = 0;
    for (const auto& f : fields) stride += scalar_size(f.type);
    // In chunks: bounded memory for any size of cloud.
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
  }
  file.commit();
}

}  // namespace umwelt::io
