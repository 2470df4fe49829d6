#pragma once
// Shared pieces of the point-cloud readers and writers (not installed).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "umwelt/error.hpp"
#include "umwelt/io/point_cloud.hpp"

namespace umwelt::io::detail {

// The whitespace-separated tokens of a header or ascii data line.
inline std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

// A whole ascii token as a number (a leading '+' allowed, as PLY and PCD writers emit).
inline bool parse_number(std::string_view t, double& v) {
  const char* b = t.data();
  const char* e = b + t.size();
  if (b != e && *b == '+') ++b;
  auto r = std::from_chars(b, e, v);
  return r.ec == std::errc() && r.ptr == e;
}

[[noreturn]] inline void fail(const std::string& what, const std::string& why) {
  throw Error(ErrorCode::invalid_argument, what + ": " + why);
}

// Scalar types a file may store a field as.
enum class Scalar { i8, u8, i16, u16, i32, u32, i64, u64, f32, f64 };
inline std::size_t scalar_size(Scalar s) {
  switch (s) {
    case Scalar::i8: case Scalar::u8: return 1;
    case Scalar::i16: case Scalar::u16: return 2;
    case Scalar::i32: case Scalar::u32: case Scalar::f32: return 4;
    default: return 8;
  }
}

// A T stored at p (unaligned), byte-swapped when `swap`. Fixed-size copies
// compile to plain loads (a memcpy of a run-time size would be a call per value).
template <class T>
inline T load_as(const unsigned char* p, bool swap) {
  if constexpr (sizeof(T) == 1) {
    T v;
    std::memcpy(&v, p, 1);
    return v;
  } else {
    using U = std::conditional_t<sizeof(T) == 2, std::uint16_t, std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>>;
    U u;
    std::memcpy(&u, p, sizeof u);
    if (swap) {
      if constexpr (sizeof(T) == 2) u = __builtin_bswap16(u);
      else if constexpr (sizeof(T) == 4) u = __builtin_bswap32(u);
      else u = __builtin_bswap64(u);
    }
    T v;
    std::memcpy(&v, &u, sizeof v);
    return v;
  }
}

// One value of type `s` at p (unaligned), byte-swapped when `swap`.
inline double load(const unsigned char* p, Scalar s, bool swap) {
  switch (s) {
    case Scalar::i8: return load_as<std::int8_t>(p, swap);
    case Scalar::u8: return load_as<std::uint8_t>(p, swap);
    case Scalar::i16: return load_as<std::int16_t>(p, swap);
    case Scalar::u16: return load_as<std::uint16_t>(p, swap);
    case Scalar::i32: return load_as<std::int32_t>(p, swap);
    case Scalar::u32: return load_as<std::uint32_t>(p, swap);
    case Scalar::i64: return double(load_as<std::int64_t>(p, swap));
    case Scalar::u64: return double(load_as<std::uint64_t>(p, swap));
    case Scalar::f32: return load_as<float>(p, swap);
    case Scalar::f64: return load_as<double>(p, swap);
  }
  return 0;
}

// The columns a file field can land in.
enum Column : int {
  c_x, c_y, c_z, c_intensity, c_label, c_ox, c_oy, c_oz, c_range, c_return, c_nreturns, c_time,
  c_rgb,                 // packed 0x00RRGGBB (PCD "rgb", PLY "rgb")
  c_red, c_green, c_blue,// separate 8-bit channels (PLY), packed on append
  c_count, c_none = -1
};

// The column of a PLY/PCD field name, or c_none (the field is skipped).
Column column_of(std::string_view name);

// Collects rows into a PointCloud, dropping those with non-finite coordinates.
class RowSink {
 public:
  // `present` lists the columns the file has; x, y and z must be among them.
  RowSink(PointCloud& cloud, const std::vector<Column>& present, std::size_t reserve, const std::string& what);
  double v[c_count] = {};
  void append();  // appends v as one row
  void finish();  // records the dropped-point warning

 private:
  PointCloud& c_;
  bool has_[c_count] = {};
  std::string what_;
};

// The whole file (an Error(io) when it cannot be read).
std::vector<unsigned char> read_file(const std::string& path);

// A field of a record for the writers: name, type, and how to fetch row i.
struct OutField {
  std::string name;
  Scalar type;
  double (*get)(const PointCloud&, std::size_t);
};
// The fields PLY/PCD writers emit for the columns present. `ply` writes rgb as
// red/green/blue uchar (what PLY readers expect), PCD as one packed "rgb".
std::vector<OutField> out_fields(const PointCloud& c, bool ply);
void store(unsigned char* p, Scalar s, double v, bool swap);
// Shortest text that reads back to the same value of type s.
std::string format_value(Scalar s, double v);

}  // namespace umwelt::io::detail
