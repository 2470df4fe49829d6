#pragma once
// OpenVDB storage of map channels beyond the dense ROI (thesis 4.3.1: keep
// every voxel seen; extract dense 32^3 patches for the CNN anywhere).
//
// Each channel is one VDB grid in global integer voxel coordinates with a
// linear transform of the resolution (index (i, j, k) = world (i, j, k) * res,
// the voxel's low corner; global voxels do not depend on any map origin, so a
// georeferenced map's .vdb is in true world coordinates): u32 and i32 channels as openvdb::Int32Grid (u32
// bit-cast; metadata "umwelt_dtype" keeps which), f32 as openvdb::FloatGrid.
// Background 0: a zero voxel is stored inactive (and pruned away by compact()
// and write()), so only what was seen costs memory. Values round-trip bit for bit. OpenVDB itself
// is hidden here (only vdb_store.cpp includes it).
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "umwelt/export.hpp"
#include "umwelt/maps/voxel_box.hpp"

namespace umwelt::maps {

class UMWELT_API VdbStore {
 public:
  explicit VdbStore(float resolution);
  ~VdbStore();
  VdbStore(VdbStore&&) noexcept;
  VdbStore& operator=(VdbStore&&) noexcept;

  float resolution() const;
  // A channel is created by its first store() or here; a second call with
  // another dtype is invalid_argument.
  void add_channel(const std::string& name, DType dtype);
  bool has_channel(const std::string& name) const;
  DType dtype(const std::string& name) const;
  std::vector<std::string> channel_names() const;  // sorted

  // Writes the block's voxels (zeros clear what was stored there).
  void store(const std::string& channel, const DenseBlock& block);
  // The stored voxels of `box`, zeros where nothing is stored (and for a
  // channel the store does not have, with dtype u32).
  DenseBlock load(const std::string& channel, const VoxelBox& box) const;
  // The size^3 block around world_center (maps::patch_box; world metres, double).
  DenseBlock extract_patch(const std::string& channel, const WorldPoint& world_center,
                           std::uint32_t size = 32) const;

  std::size_t active_voxels(const std::string& channel) const;
  // Calls fn(voxel, bits) for every active voxel of a channel (none when the
  // channel does not exist), in OpenVDB's tree order.
  void for_each_active(const std::string& channel, const std::function<void(const VoxelCoord&, std::uint32_t)>& fn) const;
  // Memory of every grid (openvdb memUsage()), bytes.
  std::uint64_t bytes() const;
  // Frees the nodes that hold no active voxel (after zeros were stored); values
  // do not change. store() leaves this to the caller: it walks the whole tree.
  void compact();
  void clear();

  // A .vdb file that standard tools (vdb_print, vdb_view, Houdini, Blender) open.
  void write(const std::string& path) const;
  // Every Int32Grid / FloatGrid of a .vdb file (other grid types are
  // invalid_argument); the resolution comes from the first grid's transform.
  static VdbStore read(const std::string& path);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace umwelt::maps
