// `umwelt`: the command line of the umwelt library.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "commands/commands.hpp"
#include "umwelt/umwelt.hpp"

namespace {
constexpr const char* kUsage = R"(usage: umwelt <command> [options]

commands:
  info PATH        what a point cloud (PLY, PCD, LAS), an image (PNG, JPEG), a DEM (GeoTIFF) or a
                   recording folder holds: points, fields, bounds, labels; image size and label ids;
                   DEM size and resolution; frames and time span
  devices          list every backend and device, what `auto` picks, and why a backend is missing
  demo [--size N]  run the same kernels on every backend and check that they agree
  infer MODEL.onnx --input x.npy [--output y.npy] [--backend B]
                   run an ONNX model on a tensor; print the output shape, a summary and the time
  segment MODEL.onnx IMAGE [--out DIR] [--labels A,B,...] [--backend B]
                   semantic segmentation of a camera image: DIR/labels.png, DIR/segmentation.png
  bench MODEL.onnx --batch N [--runs R] [--backend B]
                   latency percentiles of an ONNX model at batch N on every backend (or B)
  simulate aerial|lz|trail|scout [--seed N] [--config FILE.json] [--out DIR] [--scans|--patches|--frames N]
                   write a simulated, labelled recording and DIR/picture.png (docs/RECORDINGS.md)
  lz dataset --out DIR [--patches N] [--seed S] [--split all|train|validation] [--models M,...]
                   simulate landing-zone patches as 32^3 network inputs (docs/LZ.md)
  lz baselines --train DIR --validation DIR --out EVALDIR [--methods plane,forest,bow]
                   train and score the plane-fit, raw-voxel forest and bag-of-words baselines
  lz evaluate EVALDIR
                   ROC curves (EVALDIR/roc.png) and AUCs of every EVALDIR/*.scores.csv
  map RECORDING [--out DIR] [--backend B] [--resolution M] [--size X,Y,Z] [--max-range M]
                   cast a recording's rays into a scrolling voxel ROI spilled to OpenVDB;
                   write DIR/map.vdb and DIR/map.png (docs/MAPS.md)
  map lz RECORDING --model MODEL.onnx [--out DIR] [--backend B] [--area X0,Y0,SIZE]
                   landing-zone safety of a 10 x 10 m area's 1 x 1 m patches after every scan;
                   write DIR/lz_heatmap.png and DIR/lz_patches.csv (docs/LZ.md)
  map trail RECORDING [--model MODEL.onnx] [--out DIR] [--backend B] [--stride N]
                   the 2.5-D semantic trail map (lidar elevation + projected camera labels) and
                   the arc planner, frame by frame; write DIR/trail_map.png, DIR/trail_plan.csv
  drive trail [--seed N] [--runs R] [--seconds S] [--model MODEL.onnx] [--out DIR] [--frames]
                   drive the simulated ATV with the trail pipeline in the loop (docs/TRAIL.md)

options:
  --help           this text
  --version        the library version

environment:
  UMWELT_BACKEND=auto|cpu|opencl|vulkan   backend for contexts (default auto)
  UMWELT_DEVICE=N                         device index within the backend
  UMWELT_THREADS=N                        cpu backend threads
  UMWELT_WORK_GROUP=N                     work-group size override (power of two)
  UMWELT_MEMORY_BUDGET=BYTES              device memory a context may hold
  UMWELT_CACHE_DIR=DIR                    kernel binary and pipeline caches
  UMWELT_AUTO_SOFTWARE=1                  let auto pick CPU-emulated devices (PoCL, lavapipe)
  UMWELT_LOG=quiet                        silence informational lines
)";
}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    std::fputs(kUsage, args.empty() ? stderr : stdout);
    return args.empty() ? 2 : 0;
  }
  if (args[0] == "--version") {
    std::printf("umwelt %s\n", umwelt::version());
    return 0;
  }
  const std::string cmd = args[0];
  args.erase(args.begin());
  try {
    if (cmd == "info") return umwelt::cli::info(args);
    if (cmd == "devices") return umwelt::cli::devices(args);
    if (cmd == "demo") return umwelt::cli::demo(args);
    if (cmd == "infer") return umwelt::cli::infer(args);
    if (cmd == "bench") return umwelt::cli::bench(args);
    if (cmd == "segment") return umwelt::cli::segment(args);
#if UMWELT_HAVE_MAPS
    if (cmd == "map") return umwelt::cli::map(args);
    if (cmd == "lz") return umwelt::cli::lz(args);
    if (cmd == "drive") return umwelt::cli::drive(args);
#else
    if (cmd == "map") throw umwelt::Error(umwelt::ErrorCode::invalid_argument, "this build has no maps (OpenVDB was not found)");
#endif
    if (cmd == "simulate") return umwelt::cli::simulate(args);
  } catch (const umwelt::Error& e) {
    std::fprintf(stderr, "umwelt %s: %s\n", cmd.c_str(), e.what());
    return 1;
  } catch (const std::exception& e) {  // e.g. a filesystem error: still a message, never an abort
    std::fprintf(stderr, "umwelt %s: %s\n", cmd.c_str(), e.what());
    return 1;
  }
  std::fprintf(stderr, "umwelt: unknown command `%s`\n\n%s", cmd.c_str(), kUsage);
  return 2;
}
