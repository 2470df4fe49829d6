#include "umwelt/maps/voxel_grid.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <vector>

#include "umwelt/error.hpp"
#include "umwelt/grid_ops.hpp"
#include "umwelt/maps/vdb_store.hpp"
#include "umwelt/ops.hpp"
#include "umwelt/raycast.hpp"

namespace umwelt::maps {
namespace {

[[noreturn]] void fail(const std::string& why) { throw Error(ErrorCode::invalid_argument, "VoxelGrid: " + why); }

ops::GridCoord to_roi(const VoxelCoord& global, const VoxelCoord& origin) {
  ops::GridCoord c{};
  for (std::size_t a = 0; a < 3; ++a) {
    const std::int64_t v = std::int64_t{global[a]} - origin[a];
    if (v < std::numeric_limits<std::int32_t>::min() || v > std::numeric_limits<std::int32_t>::max())
      fail("box too far from the ROI");
    c[a] = static_cast<std::int32_t>(v);
  }
  return c;
}

// A 1 GiB grid spills with one slab at a time, not with a device and a host
// copy of each channel.
constexpr std::size_t kSlabVoxels = VoxelGrid::store_slab_voxels;

// `box` cut along z, then y, into slabs of at most kSlabVoxels voxels.
std::vector<VoxelBox> slabs(const VoxelBox& box) {
  std::vector<VoxelBox> out;
  if (box.empty()) return out;
  const std::size_t row = box.size[0], plane = row * box.size[1];
  const std::uint32_t rows = static_cast<std::uint32_t>(std::max<std::size_t>(1, kSlabVoxels / row));
  const std::uint32_t planes = static_cast<std::uint32_t>(std::max<std::size_t>(1, kSlabVoxels / plane));
  for (std::uint32_t z = 0; z < box.size[2]; z += planes) {
    VoxelBox s = box;
    s.lo[2] = box.lo[2] + static_cast<std::int32_t>(z);
    s.size[2] = std::min(planes, box.size[2] - z);
    if (plane <= kSlabVoxels) {
      out.push_back(s);
      continue;
    }
    for (std::uint32_t y = 0; y < box.size[1]; y += rows) {  // one plane is too large: runs of rows
      VoxelBox r = s;
      r.lo[1] = box.lo[1] + static_cast<std::int32_t>(y);
      r.size[1] = std::min(rows, box.size[1] - y);
      out.push_back(r);
    }
  }
  return out;
}

}  // namespace

std::vector<ChannelSpec> counter_channels(bool log_odds, bool marks) {
  std::vector<ChannelSpec> c{{"hits", DType::u32}, {"passes", DType::u32}};
  if (log_odds) c.push_back({"log_odds", DType::f32});
  if (marks) c.push_back({"marks", DType::u32});
  return c;
}

namespace {

// round(world / resolution) as a voxel index, refused when not finite or beyond 10^9 voxels.
std::int32_t whole_voxels(double world, double resolution, const char* what) {
  const double v = std::round(world / resolution);
  if (!(std::abs(v) < 1e9)) fail(std::string(what) + " out of range (" + std::to_string(world) + " m)");
  return static_cast<std::int32_t>(v);
}

}  // namespace

VoxelGrid::VoxelGrid(Context& ctx, const GridGeometry& geometry, std::vector<ChannelSpec> channels,
                     const WorldPoint& world_origin)
    : ctx_(&ctx), geom_(geometry) {
  if (!(geom_.resolution > 0.f) || !std::isfinite(geom_.resolution)) fail("resolution must be positive");
  for (std::size_t a = 0; a < 3; ++a) {
    world_origin_[a] = whole_voxels(world_origin[a], geom_.resolution, "world origin");
    const std::int64_t o = std::int64_t{world_origin_[a]} + whole_voxels(geom_.roi_min[a], geom_.resolution, "roi_min");
    if (!(std::abs(o) < 1000000000)) fail("roi_min out of range");
    origin_[a] = static_cast<std::int32_t>(o);
  }
  init(std::move(channels));
}

VoxelGrid::VoxelGrid(Context& ctx, const WorldPoint& center, float resolution, const std::array<std::uint32_t, 3>& dims,
                     std::vector<ChannelSpec> channels, const std::optional<WorldPoint>& world_origin)
    : ctx_(&ctx) {
  if (!(resolution > 0.f) || !std::isfinite(resolution)) fail("resolution must be positive");
  geom_.resolution = resolution;
  geom_.dims = dims;
  VoxelCoord c{};
  for (std::size_t a = 0; a < 3; ++a) {
    // floor, as world_to_voxel, once the range is known to fit.
    whole_voxels(center[a], resolution, "centre");
    c[a] = world_to_voxel(center, resolution)[a];
    origin_[a] = c[a] - static_cast<std::int32_t>(dims[a] / 2);
    world_origin_[a] = world_origin ? whole_voxels((*world_origin)[a], resolution, "world origin") : c[a];
  }
  init(std::move(channels));
}

void VoxelGrid::init(std::vector<ChannelSpec> channels) {
  for (std::size_t a = 0; a < 3; ++a) {
    if (geom_.dims[a] == 0) fail("dims must be positive");
    if (geom_.ring[a] >= geom_.dims[a]) fail("ring offsets must be below dims");
  }
  update_roi_min();
  if (channels.empty()) fail("a grid needs at least one channel");
  for (std::size_t i = 0; i < channels.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (channels[i].name == channels[j].name) fail("channel `" + channels[i].name + "` named twice");
  for (const ChannelSpec& s : channels)
    if (s.components == 0 || s.components > 1024) fail("channel `" + s.name + "` needs 1..1024 components");
  specs_ = std::move(channels);
  for (const ChannelSpec& s : specs_) {
    tensors_.push_back(s.components == 1 ? ctx_->tensor(s.dtype, {geom_.storage_size()})
                                         : ctx_->tensor(s.dtype, {s.components, geom_.storage_size()}));
    ops::fill_bits(*ctx_, tensors_.back(), s.empty_bits);
  }
}

// The device's ROI corner, relative to the world origin: an exact integer
// difference, then one rounding to float.
void VoxelGrid::update_roi_min() {
  for (std::size_t a = 0; a < 3; ++a)
    geom_.roi_min[a] =
        static_cast<float>(static_cast<double>(std::int64_t{origin_[a]} - world_origin_[a]) * geom_.resolution);
}

std::array<float, 3> VoxelGrid::to_local(const WorldPoint& world) const {
  const WorldPoint o = world_origin();
  return {static_cast<float>(world[0] - o[0]), static_cast<float>(world[1] - o[1]),
          static_cast<float>(world[2] - o[2])};
}

VoxelBox VoxelGrid::roi() const { return VoxelBox{origin_, geom_.dims}; }

std::size_t VoxelGrid::find(const std::string& name) const {
  for (std::size_t i = 0; i < specs_.size(); ++i)
    if (specs_[i].name == name) return i;
  fail("no channel `" + name + "`");
}

bool VoxelGrid::has_channel(const std::string& name) const {
  for (const ChannelSpec& s : specs_)
    if (s.name == name) return true;
  return false;
}

const Tensor& VoxelGrid::channel(const std::string& name) const { return tensors_[find(name)]; }

Tensor VoxelGrid::component(const std::string& name, std::uint32_t c) const {
  const std::size_t i = find(name);
  if (c >= specs_[i].components)
    fail("channel `" + name + "` has " + std::to_string(specs_[i].components) + " components, not " +
         std::to_string(c + 1));
  if (specs_[i].components == 1) return tensors_[i];
  return tensors_[i].slice(0, c, c + 1).reshape({geom_.storage_size()});
}

void VoxelGrid::scroll(std::int32_t dx, std::int32_t dy, std::int32_t dz) {
  const std::int32_t d[3] = {dx, dy, dz};
  if (dx == 0 && dy == 0 && dz == 0) return;
  const VoxelBox old_roi = roi();
  VoxelBox new_roi = old_roi;
  bool everything = false;
  for (std::size_t a = 0; a < 3; ++a) {
    const std::int64_t lo = std::int64_t{origin_[a]} + d[a];
    if (std::abs(lo) > 1000000000) fail("scroll beyond 10^9 voxels");
    new_roi.lo[a] = static_cast<std::int32_t>(lo);
    if (static_cast<std::uint64_t>(std::abs(std::int64_t{d[a]})) >= geom_.dims[a]) everything = true;
  }
  // 1. What leaves goes to the store (read in the old geometry).
  if (store_)
    for (const VoxelBox& b : box_minus(old_roi, new_roi))
      for (const VoxelBox& slab : slabs(b))
        for (const ChannelSpec& s : specs_) store_->store(s.name, read(s.name, slab));
  // 2. Re-index: ROI voxel v of the new ROI is old ROI voxel v + d, so it
  // lives at physical (v + d + ring) mod dims.
  for (std::size_t a = 0; a < 3; ++a) {
    const std::int64_t n = geom_.dims[a];
    geom_.ring[a] = static_cast<std::uint32_t>((((std::int64_t{geom_.ring[a]} + d[a]) % n) + n) % n);
    origin_[a] = new_roi.lo[a];
  }
  update_roi_min();
  // 3. Clear what entered, then fill it from the store.
  const std::vector<VoxelBox> entered = box_minus(new_roi, old_roi);
  for (std::size_t i = 0; i < specs_.size(); ++i) {
    if (everything) {
      ops::fill_bits(*ctx_, tensors_[i], specs_[i].empty_bits);
      continue;
    }
    for (const VoxelBox& b : entered) {
      const ops::GridCoord lo = to_roi(b.lo, origin_);
      const ops::GridCoord hi{lo[0] + static_cast<std::int32_t>(b.size[0]), lo[1] + static_cast<std::int32_t>(b.size[1]),
                              lo[2] + static_cast<std::int32_t>(b.size[2])};
      for (std::uint32_t c = 0; c < specs_[i].components; ++c)
        ops::grid_fill(*ctx_, geom_, component(specs_[i].name, c), lo, hi, specs_[i].empty_bits);
    }
  }
  if (!store_) return;
  std::vector<const ChannelSpec*> stored;  // channels of which the store holds anything (counted once)
  for (const ChannelSpec& s : specs_)
    if (store_->has_channel(s.name) && store_->active_voxels(s.name) > 0) stored.push_back(&s);
  for (const VoxelBox& b : entered)
    for (const VoxelBox& slab : slabs(b))
      for (const ChannelSpec* s : stored) {
        DenseBlock blk = store_->load(s->name, slab);
        bool any = false;
        for (std::uint32_t v : blk.bits) any = any || v != 0u;
        if (any) write(s->name, blk);
      }
}

bool VoxelGrid::scroll_to(const WorldPoint& position, std::uint32_t slack) {
  const VoxelCoord p = world_to_voxel(position, geom_.resolution);
  std::int32_t d[3] = {0, 0, 0};
  bool moved = false;
  for (std::size_t a = 0; a < 3; ++a) {
    if (a == 2 && geom_.two_d()) continue;
    const std::int64_t centre = std::int64_t{origin_[a]} + geom_.dims[a] / 2;
    const std::int64_t off = std::int64_t{p[a]} - centre;
    if (static_cast<std::uint64_t>(std::abs(off)) > slack) {
      d[a] = static_cast<std::int32_t>(off);
      moved = true;
    }
  }
  if (moved) scroll(d[0], d[1], d[2]);
  return moved;
}

Tensor VoxelGrid::read_tensor(const std::string& name, const VoxelBox& box, std::uint32_t c) const {
  const std::size_t i = find(name);
  const Tensor channel = component(name, c);
  Tensor out = ctx_->tensor(specs_[i].dtype, {box.size[2], box.size[1], box.size[0]});
  if (!box.empty()) ops::grid_read(*ctx_, geom_, channel, to_roi(box.lo, origin_), out);
  return out;
}

DenseBlock VoxelGrid::read(const std::string& name, const VoxelBox& box, std::uint32_t c) const {
  DenseBlock b;
  b.box = box;
  b.dtype = specs_[find(name)].dtype;
  component(name, c);  // checks c
  if (box.empty()) return b;
  const Tensor t = read_tensor(name, box, c);
  b.bits = t.buffer().download_as<std::uint32_t>(t.offset(), t.numel());
  return b;
}

void VoxelGrid::write(const std::string& name, const DenseBlock& block, std::uint32_t c) {
  const std::size_t i = find(name);
  const Tensor channel = component(name, c);
  if (block.dtype != specs_[i].dtype) fail("block dtype differs from channel `" + name + "`");
  if (block.bits.size() != block.box.count()) fail("block size does not match its box");
  if (box_intersection(block.box, roi()).empty()) return;
  Tensor in = ctx_->tensor(specs_[i].dtype, {block.box.size[2], block.box.size[1], block.box.size[0]});
  in.buffer().upload(block.bits.data(), block.bits.size() * 4, in.offset() * 4);
  ops::grid_write(*ctx_, geom_, channel, to_roi(block.box.lo, origin_), in);
}

void VoxelGrid::clear() {
  for (std::size_t i = 0; i < tensors_.size(); ++i) ops::fill_bits(*ctx_, tensors_[i], specs_[i].empty_bits);
}

void VoxelGrid::set_store(VdbStore* store) {
  if (store)
    for (const ChannelSpec& s : specs_) {
      if (s.empty_bits != 0u) fail("channel `" + s.name + "` has a nonzero empty value; the VDB store keeps zero-background channels only");
      if (s.components != 1u) fail("channel `" + s.name + "` has several components; the VDB store keeps single-component channels only");
    }
  store_ = store;
}

std::uint64_t VoxelGrid::bytes() const {
  std::uint64_t n = 0;
  for (const Tensor& t : tensors_) n += std::uint64_t{t.numel()} * 4u;
  return n;
}

std::uint64_t VoxelGrid::bytes_for(const GridGeometry& geometry, const std::vector<ChannelSpec>& channels) {
  std::uint64_t components = 0;
  for (const ChannelSpec& s : channels) components += s.components;
  return std::uint64_t{geometry.storage_size()} * 4u * components;
}

void VoxelGrid::spill() {
  if (!store_) fail("spill() needs a store (set_store)");
  for (const VoxelBox& slab : slabs(roi()))
    for (const ChannelSpec& s : specs_) store_->store(s.name, read(s.name, slab));
}

void VoxelGrid::load_from_store() {
  if (!store_) fail("load_from_store() needs a store (set_store)");
  for (const VoxelBox& slab : slabs(roi()))
    for (const ChannelSpec& s : specs_) {
      DenseBlock b = store_->load(s.name, slab);
      b.dtype = s.dtype;
      write(s.name, b);
    }
}

DenseBlock extract_patch(const VoxelGrid& grid, const VdbStore* store, const std::string& channel,
                         const WorldPoint& world_center, std::uint32_t size) {
  const VoxelBox box = patch_box(world_center, grid.geometry().resolution, size);
  DenseBlock out = grid.read(channel, box);
  if (!store) return out;
  const VoxelBox inside = box_intersection(box, grid.roi());
  if (inside == box) return out;
  const DenseBlock stored = store->load(channel, box);
  std::size_t i = 0;
  for (std::int64_t z = box.lo[2]; z < box.hi(2); ++z)
    for (std::int64_t y = box.lo[1]; y < box.hi(1); ++y)
      for (std::int64_t x = box.lo[0]; x < box.hi(0); ++x, ++i)
        if (!inside.contains(x, y, z)) out.bits[i] = stored.bits[i];
  return out;
}

VoxelGrid::ScanStats VoxelGrid::insert_scan(const Tensor& points, const Tensor& origins,
                                            const ops::RayOptions& options, const ops::LogOddsParams& log_odds) {
  if (!has_channel("hits") || !has_channel("passes")) fail("insert_scan needs `hits` and `passes` channels");
  const bool per_scan = has_channel("log_odds");
  if (per_scan && !has_channel("marks")) fail("a `log_odds` channel needs a `marks` channel (the per-scan rule)");
  if (!stats_.buffer().valid()) stats_ = ctx_->tensor(DType::u32, {ops::kRayStats});
  ops::fill(*ctx_, stats_, 0u);
  if (per_scan) {
    // Distinct voxels of one scan; when a scan touches more, scan_logodds sweeps the whole grid.
    if (!touched_.buffer().valid())
      touched_ = ctx_->tensor(DType::u32, {std::min<std::size_t>(geom_.storage_size(), std::size_t{8} << 20)});
    if (scan_mark_ >= (1u << 30)) {  // marks hold 2 * scan + 1 < 2^31: start the numbering again
      ops::fill_bits(*ctx_, channel("marks"), 0u);
      scan_mark_ = 0;
    }
    const ops::ScanMarks marks{channel("marks"), touched_, ++scan_mark_};
    ops::ray_count(*ctx_, geom_, points, origins, options, channel("hits"), channel("passes"), stats_, &marks);
    ops::scan_logodds(*ctx_, geom_, marks, stats_, channel("log_odds"), log_odds);
  } else {
    ops::ray_count(*ctx_, geom_, points, origins, options, channel("hits"), channel("passes"), stats_);
  }
  ++scans_;
  const auto v = stats_.download<std::uint32_t>();
  ScanStats out{};
  std::copy(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(out.size()), out.begin());
  return out;
}

VoxelGrid::ScanStats VoxelGrid::insert_scan(std::span<const double> points, std::span<const double> origins,
                                            const ops::RayOptions& options, const ops::LogOddsParams& log_odds) {
  if (points.size() % 3 != 0 || origins.size() % 3 != 0 || origins.empty())
    fail("insert_scan takes x, y, z triples: " + std::to_string(points.size()) + " point and " +
         std::to_string(origins.size()) + " origin values");
  if (points.empty()) return ScanStats{};
  Tensor p = ctx_->tensor(DType::f32, {points.size() / 3, 3}), o = ctx_->tensor(DType::f32, {origins.size() / 3, 3});
  p.upload(local_f32(points, world_origin()));
  o.upload(local_f32(origins, world_origin()));
  return insert_scan(p, o, options, log_odds);
}

std::vector<float> local_f32(std::span<const double> xyz, const WorldPoint& world_origin) {
  std::vector<float> out(xyz.size());
  for (std::size_t i = 0; i < xyz.size(); ++i) out[i] = static_cast<float>(xyz[i] - world_origin[i % 3]);
  return out;
}

}  // namespace umwelt::maps
