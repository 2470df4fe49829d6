// DEMs through GDAL (Debian's libgdal-dev).
#include "umwelt/io/dem.hpp"

#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <mutex>

#include "umwelt/error.hpp"
#include "umwelt/file.hpp"

namespace umwelt::io {

namespace {
void init() {
  static std::once_flag once;
  std::call_once(once, [] {
    GDALAllRegister();
    CPLSetErrorHandler(CPLQuietErrorHandler);  // errors reach the caller as exceptions, not stderr
  });
}
std::string last_error() {
  const char* m = CPLGetLastErrorMsg();
  return m && *m ? m : "unknown GDAL error";
}
struct Close {
  void operator()(GDALDataset* d) const { GDALClose(d); }
};
}  // namespace

void write_geotiff(const std::string& path, const Dem& dem) {
  init();
  if (dem.width <= 0 || dem.height <= 0 || dem.z.size() != std::size_t(dem.width) * std::size_t(dem.height))
    throw Error(ErrorCode::invalid_argument, path + ": DEM size does not match its samples");
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  if (!drv) throw Error(ErrorCode::io, path + ": GDAL has no GTiff driver");
  // All or nothing (umwelt/file.hpp): GDAL writes the temporary file, which is
  // checked after GDALClose and read back before it is renamed into place.
  OutputFile file(path);
  CPLErrorReset();
  std::unique_ptr<GDALDataset, Close> ds(
      drv->Create(file.temp_path().c_str(), dem.width, dem.height, 1, GDT_Float32, nullptr));
  if (!ds) throw Error(ErrorCode::io, path + ": cannot create: " + last_error());
  double gt[6] = {dem.west, dem.resolution, 0, dem.north, 0, -dem.resolution};
  ds->SetGeoTransform(gt);
  if (!dem.srs.empty()) {  // WKT, or anything GDAL understands ("EPSG:32617")
    OGRSpatialReference srs;
    if (srs.SetFromUserInput(dem.srs.c_str()) != OGRERR_NONE || ds->SetSpatialRef(&srs) != CE_None)
      throw Error(ErrorCode::invalid_argument, path + ": spatial reference `" + dem.srs + "` not understood: " + last_error());
  }
  if (ds->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, dem.width, dem.height, const_cast<float*>(dem.z.data()), dem.width,
                                     dem.height, GDT_Float32, 0, 0) != CE_None)
    throw Error(ErrorCode::io, path + ": write failed: " + last_error());
  CPLErrorReset();
  ds.reset();  // GDALClose writes what GDAL buffered; it reports failure only through CPLError
  if (CPLGetLastErrorType() >= CE_Failure) throw Error(ErrorCode::io, path + ": write failed: " + last_error());
  Dem back;
  try {
    back = read_dem(file.temp_path());
  } catch (const Error& e) {
    throw Error(ErrorCode::io, path + ": write failed: the file written does not read back: " + e.what());
  }
  if (back.width != dem.width || back.height != dem.height ||
      std::memcmp(back.z.data(), dem.z.data(), dem.z.size() * sizeof(float)) != 0)
    throw Error(ErrorCode::io, path + ": write failed: the file written does not read back the same");
  file.commit();
}

Dem read_dem(const std::string& path) {
  init();
  CPLErrorReset();
  std::unique_ptr<GDALDataset, Close> ds(static_cast<GDALDataset*>(GDALOpen(path.c_str(), GA_ReadOnly)));
  if (!ds) throw Error(ErrorCode::invalid_argument, path + ": not a raster GDAL reads: " + last_error());
  if (ds->GetRasterCount() < 1) throw Error(ErrorCode::invalid_argument, path + ": has no raster band");
  Dem d;
  d.width = ds->GetRasterXSize(), d.height = ds->GetRasterYSize();
  if (d.width <= 0 || d.height <= 0 || double(d.width) * double(d.height) > 4e8)
    throw Error(ErrorCode::invalid_argument, path + ": raster of " + std::to_string(d.width) + " x " +
                                                 std::to_string(d.height) + " samples refused (at most 4e8)");
  double gt[6];
  if (ds->GetGeoTransform(gt) != CE_None) throw Error(ErrorCode::invalid_argument, path + ": has no geotransform");
  if (gt[2] != 0 || gt[4] != 0 || !(gt[1] > 0) || std::abs(gt[1] + gt[5]) > 1e-9 * gt[1])
    throw Error(ErrorCode::invalid_argument, path + ": not a north-up raster with square samples");
  d.west = gt[0], d.north = gt[3], d.resolution = gt[1];
  if (const char* wkt = ds->GetProjectionRef()) d.srs = wkt;
  d.z.resize(std::size_t(d.width) * std::size_t(d.height));
  if (ds->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, d.width, d.height, d.z.data(), d.width, d.height, GDT_Float32, 0,
                                     0) != CE_None)
    throw Error(ErrorCode::invalid_argument, path + ": read failed: " + last_error());
  return d;
}

}  // namespace umwelt::io
