// VdbStore on OpenVDB: one Int32Grid or FloatGrid per channel.
#include "umwelt/maps/vdb_store.hpp"

// OpenVDB's templates (grids, trees, metadata) must keep default visibility
// although umwelt_maps hides its own symbols: libopenvdb shares their type
// information and registries with the code that instantiates them, and
// openvdb::initialize() crashes when this library's copies are hidden.
#pragma GCC visibility push(default)
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Prune.h>
#pragma GCC visibility pop

#include <algorithm>
#include <bit>
#include <map>
#include <mutex>

#include "umwelt/error.hpp"
#include "umwelt/file.hpp"

namespace umwelt::maps {
namespace {

constexpr const char* kDtypeMeta = "umwelt_dtype";

void init_openvdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

const char* dtype_name(DType d) { return d == DType::f32 ? "f32" : d == DType::i32 ? "i32" : "u32"; }

// io::File's format from Archive's (protected) stream writer, onto any seekable stream.
struct ArchiveWriter : openvdb::io::Archive {
  void write_to(std::ostream& os, const openvdb::GridPtrVec& grids) const {
    Archive::write(os, grids, /*seekable=*/true);
  }
};

[[noreturn]] void fail(const std::string& why) { throw Error(ErrorCode::invalid_argument, "VdbStore: " + why); }

openvdb::Coord coord(std::int64_t x, std::int64_t y, std::int64_t z) {
  return openvdb::Coord(static_cast<openvdb::Int32>(x), static_cast<openvdb::Int32>(y), static_cast<openvdb::Int32>(z));
}

template <class GridT, class ToValue>
void store_into(GridT& grid, const DenseBlock& b, ToValue to_value) {
  auto acc = grid.getAccessor();
  const VoxelBox& box = b.box;
  std::size_t i = 0;
  for (std::int64_t z = box.lo[2]; z < box.hi(2); ++z)
    for (std::int64_t y = box.lo[1]; y < box.hi(1); ++y)
      for (std::int64_t x = box.lo[0]; x < box.hi(0); ++x, ++i) {
        const openvdb::Coord c = coord(x, y, z);
        if (b.bits[i] != 0u) {
          acc.setValueOn(c, to_value(b.bits[i]));
        } else if (acc.isValueOn(c) || acc.getValue(c) != typename GridT::ValueType(0)) {
          acc.setValueOff(c, typename GridT::ValueType(0));
        }
      }
}

template <class GridT, class ToBits>
void load_from(const GridT& grid, DenseBlock& b, ToBits to_bits) {
  auto acc = grid.getConstAccessor();
  const VoxelBox& box = b.box;
  std::size_t i = 0;
  for (std::int64_t z = box.lo[2]; z < box.hi(2); ++z)
    for (std::int64_t y = box.lo[1]; y < box.hi(1); ++y)
      for (std::int64_t x = box.lo[0]; x < box.hi(0); ++x, ++i) b.bits[i] = to_bits(acc.getValue(coord(x, y, z)));
}

}  // namespace

struct VdbStore::Impl {
  float resolution = 0.25f;
  struct Channel {
    DType dtype = DType::u32;
    openvdb::Int32Grid::Ptr ints;   // u32, i32
    openvdb::FloatGrid::Ptr floats; // f32
    openvdb::GridBase::Ptr base() const {
      return ints ? openvdb::GridBase::Ptr(ints) : openvdb::GridBase::Ptr(floats);
    }
  };
  std::map<std::string, Channel> channels;

  Channel& add(const std::string& name, DType dtype) {
    auto it = channels.find(name);
    if (it != channels.end()) {
      if (it->second.dtype != dtype)
        fail("channel `" + name + "` holds " + dtype_name(it->second.dtype) + ", not " + dtype_name(dtype));
      return it->second;
    }
    Channel c;
    c.dtype = dtype;
    const auto transform = openvdb::math::Transform::createLinearTransform(static_cast<double>(resolution));
    if (dtype == DType::f32) {
      c.floats = openvdb::FloatGrid::create(0.f);
      c.floats->setTransform(transform);
    } else {
      c.ints = openvdb::Int32Grid::create(0);
      c.ints->setTransform(transform);
    }
    openvdb::GridBase::Ptr g = c.base();
    g->setName(name);
    g->setGridClass(openvdb::GRID_UNKNOWN);
    g->insertMeta(kDtypeMeta, openvdb::StringMetadata(dtype_name(dtype)));
    return channels.emplace(name, std::move(c)).first->second;
  }
};

VdbStore::VdbStore(float resolution) : impl_(std::make_unique<Impl>()) {
  if (!(resolution > 0.f) || !std::isfinite(resolution)) fail("resolution must be positive");
  init_openvdb();
  impl_->resolution = resolution;
}
VdbStore::~VdbStore() = default;
VdbStore::VdbStore(VdbStore&&) noexcept = default;
VdbStore& VdbStore::operator=(VdbStore&&) noexcept = default;

float VdbStore::resolution() const { return impl_->resolution; }

void VdbStore::add_channel(const std::string& name, DType dtype) { impl_->add(name, dtype); }

bool VdbStore::has_channel(const std::string& name) const { return impl_->channels.count(name) != 0; }

DType VdbStore::dtype(const std::string& name) const {
  auto it = impl_->channels.find(name);
  if (it == impl_->channels.end()) fail("no channel `" + name + "`");
  return it->second.dtype;
}

std::vector<std::string> VdbStore::channel_names() const {
  std::vector<std::string> out;
  for (const auto& [name, c] : impl_->channels) out.push_back(name);
  return out;
}

void VdbStore::store(const std::string& channel, const DenseBlock& block) {
  if (block.bits.size() != block.box.count())
    fail("block of " + std::to_string(block.bits.size()) + " values for a box of " +
         std::to_string(block.box.count()) + " voxels");
  Impl::Channel& c = impl_->add(channel, block.dtype);
  if (c.floats)
    store_into(*c.floats, block, [](std::uint32_t v) { return std::bit_cast<float>(v); });
  else
    store_into(*c.ints, block, [](std::uint32_t v) { return std::bit_cast<std::int32_t>(v); });
}

DenseBlock VdbStore::load(const std::string& channel, const VoxelBox& box) const {
  DenseBlock b;
  b.box = box;
  b.bits.assign(box.count(), 0u);
  auto it = impl_->channels.find(channel);
  if (it == impl_->channels.end()) return b;
  b.dtype = it->second.dtype;
  if (it->second.floats)
    load_from(*it->second.floats, b, [](float v) { return std::bit_cast<std::uint32_t>(v); });
  else
    load_from(*it->second.ints, b, [](std::int32_t v) { return std::bit_cast<std::uint32_t>(v); });
  return b;
}

DenseBlock VdbStore::extract_patch(const std::string& channel, const WorldPoint& world_center,
                                   std::uint32_t size) const {
  return load(channel, patch_box(world_center, impl_->resolution, size));
}

std::size_t VdbStore::active_voxels(const std::string& channel) const {
  auto it = impl_->channels.find(channel);
  if (it == impl_->channels.end()) return 0;
  return static_cast<std::size_t>(it->second.base()->activeVoxelCount());
}

void VdbStore::for_each_active(const std::string& channel,
                               const std::function<void(const VoxelCoord&, std::uint32_t)>& fn) const {
  auto it = impl_->channels.find(channel);
  if (it == impl_->channels.end()) return;
  auto visit = [&](const auto& grid) {
    for (auto v = grid->cbeginValueOn(); v; ++v) {
      if (!v.isVoxelValue()) continue;  // tiles: the store writes voxels only
      const openvdb::Coord c = v.getCoord();
      fn(VoxelCoord{c.x(), c.y(), c.z()}, std::bit_cast<std::uint32_t>(*v));
    }
  };
  if (it->second.ints)
    visit(it->second.ints);
  else
    visit(it->second.floats);
}

std::uint64_t VdbStore::bytes() const {
  std::uint64_t n = 0;
  for (const auto& [name, c] : impl_->channels) n += static_cast<std::uint64_t>(c.base()->memUsage());
  return n;
}

void VdbStore::clear() { impl_->channels.clear(); }

void VdbStore::compact() {
  for (auto& [name, c] : impl_->channels) {
    if (c.floats) openvdb::tools::pruneInactive(c.floats->tree());
    if (c.ints) openvdb::tools::pruneInactive(c.ints->tree());
  }
}

void VdbStore::write(const std::string& path) const {
  // Pruning changes no value (only frees nodes that hold nothing active).
  for (auto& [name, c] : impl_->channels) {
    if (c.floats) openvdb::tools::pruneInactive(c.floats->tree());
    if (c.ints) openvdb::tools::pruneInactive(c.ints->tree());
  }
  openvdb::GridPtrVec grids;
  for (const auto& [name, c] : impl_->channels) grids.push_back(c.base());
  // openvdb::io::File writes through an unchecked std::ofstream; the same bytes
  // (Archive::write, seekable) go through OutputFile instead: all or nothing,
  // every write checked (umwelt/file.hpp).
  OutputFile file(path);
  try {
    ArchiveWriter().write_to(file.stream(), grids);
  } catch (const openvdb::Exception& e) {
    throw Error(ErrorCode::io, "VdbStore: cannot write `" + path + "`: " + e.what());
  }
  file.commit();
}

VdbStore VdbStore::read(const std::string& path) {
  init_openvdb();
  openvdb::GridPtrVecPtr grids;
  try {
    openvdb::io::File file(path);
    file.open();
    grids = file.getGrids();
    file.close();
  } catch (const openvdb::Exception& e) {
    throw Error(ErrorCode::io, "VdbStore: cannot read `" + path + "`: " + e.what());
  }
  float resolution = 0.25f;
  if (grids && !grids->empty()) resolution = static_cast<float>((*grids)[0]->voxelSize()[0]);
  VdbStore store(resolution);
  for (const auto& g : *grids) {
    Impl::Channel c;
    if (auto ints = openvdb::gridPtrCast<openvdb::Int32Grid>(g)) {
      c.ints = ints;
      c.dtype = DType::i32;
      if (auto m = g->getMetadata<openvdb::StringMetadata>(kDtypeMeta); m && m->value() == "u32") c.dtype = DType::u32;
    } else if (auto floats = openvdb::gridPtrCast<openvdb::FloatGrid>(g)) {
      c.floats = floats;
      c.dtype = DType::f32;
    } else {
      fail("`" + path + "`: grid `" + g->getName() + "` of type " + g->valueType() + " is not int32 or float");
    }
    store.impl_->channels[g->getName()] = std::move(c);
  }
  return store;
}

}  // namespace umwelt::maps
