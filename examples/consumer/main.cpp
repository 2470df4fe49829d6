// A program built against the installed umwelt package (find_package(umwelt COMPONENTS ...)).
// Each part checks its result against a known answer; any wrong answer exits with 1.
//
//   1. runtime: a fill and a reduction on whatever device `auto` picks;
//   2. ONNX import + network executor: ONNX's own Conv3d test case (Debian libonnx-testdata)
//      against its reference output;
//   3. a map pipeline: three scans of rays from a moving sensor, written through a PLY file
//      (umwelt::io), cast into a scrolling maps::VoxelGrid that spills to a maps::VdbStore;
//      the stored hit counts must equal the rays' end voxels counted on the host;
//   4. voxnet and sim: a network of the wrong shape is refused by voxnet::Classifier (its
//      Error is caught here, across the library boundary), and a simulated ray hits a box
//      where it must.
//
//   usage: umwelt_consumer [ONNX_CASE_DIR] [SCRATCH_DIR]
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <umwelt/io/point_cloud.hpp>
#include <umwelt/maps/vdb_store.hpp>
#include <umwelt/maps/voxel_grid.hpp>
#include <umwelt/onnx/import.hpp>
#include <umwelt/sim/geometry.hpp>
#include <umwelt/umwelt.hpp>
#include <umwelt/voxnet/classifier.hpp>

namespace fs = std::filesystem;
using namespace umwelt;

namespace {

int failures = 0;

void check(bool ok, const std::string& what) {
  std::printf("%s %s\n", ok ? "ok  " : "FAIL", what.c_str());
  if (!ok) ++failures;
}

void runtime_part(Context& ctx) {
  Tensor x = ctx.tensor(DType::f32, {1000});
  Tensor total = ctx.tensor(DType::f32, {1});
  ops::fill(ctx, x, 0.5f);
  ops::reduce(ctx, ops::ReduceOp::sum, x, total);
  const float sum = total.download<float>()[0];
  check(sum == 500.f, "runtime: sum of 1000 x 0.5 = " + std::to_string(sum));
}

// ONNX's test runner rule: |got - want| <= 1e-7 + 1e-3 |want|.
bool close(const nn::HostTensor& got, const nn::HostTensor& want) {
  if (got.shape != want.shape) return false;
  for (std::size_t i = 0; i < got.data.size(); ++i)
    if (!(std::abs(double(got.data[i]) - want.data[i]) <= 1e-7 + 1e-3 * std::abs(double(want.data[i])))) return false;
  return true;
}

void onnx_part(Context& ctx, const fs::path& dir) {
  onnx::Model model = onnx::load_model((dir / "model.onnx").string());
  const nn::HostTensor input = onnx::load_tensor((dir / "test_data_set_0" / "input_0.pb").string());
  const nn::HostTensor want = onnx::load_tensor((dir / "test_data_set_0" / "output_0.pb").string());
  nn::Network net(ctx, std::move(model.graph));
  const std::vector<nn::HostTensor> got = net.run({input});
  check(got.size() == 1 && close(got[0], want),
        "onnx: " + dir.filename().string() + " output " + (got.empty() ? "?" : to_string(got[0].shape)) +
            " matches ONNX's reference " + to_string(want.shape));

  // voxnet::Classifier wants [B, 1, S, S, S] -> [B, K]; this model is not one.
  onnx::Model again = onnx::load_model((dir / "model.onnx").string());
  try {
    voxnet::Classifier classifier(ctx, std::move(again.graph));
    check(false, "voxnet: a conv3d feature map network was accepted as a classifier");
  } catch (const Error& e) {
    check(e.code() == ErrorCode::invalid_argument, std::string("voxnet: refused a non-classifier: ") + e.what());
  }
}

void map_part(Context& ctx, const fs::path& scratch) {
  constexpr float kRes = 0.25f;
  const std::array<std::uint32_t, 3> dims{96, 96, 32};  // 24 x 24 x 8 m
  maps::VoxelGrid grid(ctx, {0.f, 0.f, 0.f}, kRes, dims);
  maps::VdbStore store(kRes);
  grid.set_store(&store);

  std::map<maps::VoxelCoord, std::uint32_t> expected;  // end voxel -> rays ending there
  std::uint64_t rays = 0;
  bool stats_ok = true;
  for (int scan = 0; scan < 3; ++scan) {
    // The sensor flies 4 m along x per scan, 2 m up; its rays end on an 11 x 11 lattice of
    // ground points (voxel centres, 1 m apart) around the spot below it.
    const std::array<float, 3> sensor{4.f * float(scan), 1.f, 2.f};
    io::PointCloud cloud;
    for (int i = -5; i <= 5; ++i)
      for (int j = -5; j <= 5; ++j) {
        cloud.x.push_back(sensor[0] + i + 0.5 * kRes);
        cloud.y.push_back(sensor[1] + j + 0.5 * kRes);
        cloud.z.push_back(-7.5 * kRes);
      }
    // Through a file and back, as a recording's frame would come.
    const fs::path ply = scratch / ("scan" + std::to_string(scan) + ".ply");
    io::write_ply(ply.string(), cloud);
    const io::PointCloud frame = io::read_point_cloud(ply.string());

    std::vector<float> points;
    for (std::size_t k = 0; k < frame.size(); ++k) {
      const std::array<float, 3> p{float(frame.x[k]), float(frame.y[k]), float(frame.z[k])};
      points.insert(points.end(), p.begin(), p.end());
      ++expected[maps::world_to_voxel(p, kRes)];
    }
    rays += frame.size();
    grid.scroll_to({sensor[0], sensor[1], 0.f});  // voxels that leave the ROI go to the store
    const maps::VoxelGrid::ScanStats st = grid.insert_scan(points, {sensor.begin(), sensor.end()});
    stats_ok = stats_ok && st[ops::kRaysIn] == frame.size() && st[ops::kHitVisits] == frame.size();
  }
  check(stats_ok, "maps: every ray of every scan ended in the ROI with one hit");
  grid.spill();

  // The stored hits, over the box of every end voxel, against the host's count.
  maps::VoxelBox box{{1 << 30, 1 << 30, 1 << 30}, {0, 0, 0}};
  std::array<std::int32_t, 3> hi{-(1 << 30), -(1 << 30), -(1 << 30)};
  for (const auto& [v, n] : expected)
    for (std::size_t a = 0; a < 3; ++a) {
      box.lo[a] = std::min(box.lo[a], v[a]);
      hi[a] = std::max(hi[a], v[a]);
    }
  for (std::size_t a = 0; a < 3; ++a) box.size[a] = static_cast<std::uint32_t>(hi[a] - box.lo[a] + 1);
  const maps::DenseBlock hits = store.load("hits", box);
  std::uint64_t stored = 0, wrong = 0;
  for (std::int64_t z = box.lo[2]; z < box.hi(2); ++z)
    for (std::int64_t y = box.lo[1]; y < box.hi(1); ++y)
      for (std::int64_t x = box.lo[0]; x < box.hi(0); ++x) {
        const std::uint32_t got = hits.at(x, y, z);
        const auto it = expected.find({std::int32_t(x), std::int32_t(y), std::int32_t(z)});
        stored += got;
        wrong += got != (it == expected.end() ? 0u : it->second);
      }
  check(stored == rays && wrong == 0 && store.active_voxels("hits") == expected.size(),
        "maps: " + std::to_string(rays) + " rays, " + std::to_string(stored) + " hits in the VDB store on " +
            std::to_string(store.active_voxels("hits")) + " voxels (" + std::to_string(expected.size()) +
            " expected), " + std::to_string(wrong) + " voxels wrong");
}

void sim_part() {
  // A 2 m cube on the ground; a ray straight down from 10 m enters its top at z = 2.
  const sim::Convex box = sim::make_box({0, 0, 1}, {1, 1, 1}, 0.3);
  const sim::Span s = sim::intersect(box, sim::Ray{{0.2, -0.1, 10}, {0, 0, -1}});
  check(s.hit() && std::abs(s.t0 - 8.0) < 1e-9, "sim: the ray enters the box after " + std::to_string(s.t0) + " m");
}

}  // namespace

int main(int argc, char** argv) {
  const fs::path onnx_case =
      argc > 1 ? fs::path(argv[1]) : fs::path("/usr/share/libonnx-testdata/data/pytorch-converted/test_Conv3d");
  const fs::path scratch = argc > 2 ? fs::path(argv[2]) : fs::temp_directory_path() / "umwelt_consumer";
  try {
    fs::create_directories(scratch);
    Context ctx;  // UMWELT_BACKEND=auto|cpu|opencl|vulkan
    std::printf("umwelt %s on %s (%s)\n", umwelt::version(), ctx.device().name.c_str(),
                std::string(to_string(ctx.backend())).c_str());
    runtime_part(ctx);
    onnx_part(ctx, onnx_case);
    map_part(ctx, scratch);
    sim_part();
  } catch (const Error& e) {
    std::fprintf(stderr, "umwelt_consumer: %s\n", e.what());
    return 1;
  }
  std::printf("%s\n", failures == 0 ? "all checks passed" : "some checks FAILED");
  return failures == 0 ? 0 : 1;
}
