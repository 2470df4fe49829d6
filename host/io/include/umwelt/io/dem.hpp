#pragma once
// Digital elevation models (DEMs) through GDAL: written as GeoTIFF (the format
// public DEMs such as USGS 3DEP come in), read from any raster GDAL opens.
#include <string>
#include <vector>

#include "umwelt/export.hpp"

namespace umwelt::io {

struct Dem {
  int width = 0, height = 0;   // samples; row 0 is the north edge
  double west = 0, north = 0;  // world coordinates of the top-left corner of sample (0, 0)
  double resolution = 1;       // m per sample (square)
  std::vector<float> z;        // height x width, row-major
  std::string srs;             // the spatial reference as WKT (empty: unknown)
  float at(int col, int row) const { return z[std::size_t(row) * std::size_t(width) + std::size_t(col)]; }
};

// Throws Error(io) naming the file and GDAL's message on failure.
UMWELT_API void write_geotiff(const std::string& path, const Dem& dem);
// Band 1 of any GDAL raster with a north-up geotransform and square samples;
// Error(invalid_argument) naming the file and the cause otherwise.
UMWELT_API Dem read_dem(const std::string& path);

}  // namespace umwelt::io
