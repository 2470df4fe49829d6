#pragma once
// Writing files so that a failed write cannot pass for a good one (docs/FORMATS.md,
// "Writing"). Every writer of the project (.npy, point clouds, recordings, maps,
// pictures, DEMs) goes through OutputFile.
#include <cstddef>
#include <memory>
#include <ostream>
#include <string>
#include <string_view>

#include "umwelt/export.hpp"

namespace umwelt {

/// One file written all or nothing. The bytes go to a temporary file in the
/// target's folder (so that the rename cannot cross file systems); commit()
/// checks every write, then flushes, syncs and closes (each checked) and renames
/// it over the target. Any failure throws umwelt::Error (ErrorCode::io) naming
/// the file and the system's reason (strerror), removes the temporary file and
/// leaves an existing target as it was; so does destruction without commit().
/// A target that exists and is no regular file (/dev/full, /dev/stdout, a FIFO;
/// also through a symlink) is written in place, every write checked. A symlink
/// to a regular file stays: the file it names is replaced.
class UMWELT_API OutputFile {
 public:
  explicit OutputFile(const std::string& path);
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  /// A seekable binary stream into the file; a failed write throws umwelt::Error
  /// (the stream's exceptions() include badbit).
  std::ostream& stream();
  void write(const void* data, std::size_t bytes);
  void write(std::string_view text) { write(text.data(), text.size()); }

  /// The file being written, for libraries that open files by name (GDAL):
  /// they must have closed it before commit().
  const std::string& temp_path() const;
  const std::string& path() const;
  /// Makes the file appear under its name; throws if anything written failed.
  void commit();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// `bytes` into `path` through OutputFile.
UMWELT_API void write_file(const std::string& path, std::string_view bytes);

/// Creates folder `dir` (and its parents) if needed and checks that a file can
/// be created in it, so that a command fails before its computation, not after.
UMWELT_API void check_writable_folder(const std::string& dir);

/// Checks that `path` can be written (a writable device, or a file in an
/// existing writable folder) without creating it.
UMWELT_API void check_writable_file(const std::string& path);

}  // namespace umwelt
