#include "umwelt/trail/pipeline.hpp"

#include <chrono>
#include <cmath>
#include <string>

#include "umwelt/error.hpp"

namespace umwelt::trail {
namespace {

[[noreturn]] void fail(const std::string& why) { throw Error(ErrorCode::invalid_argument, "trail::Pipeline: " + why); }

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

}  // namespace

Pipeline::Pipeline(Context& ctx, const CameraRig& rig, const maps::WorldPoint& start, const PipelineOptions& options,
                   std::optional<nn::Graph> network, const SegmenterInput& input)
    : ctx_(&ctx), rig_(rig), opt_(options), map_(ctx, start, options.map), planner_(options.planner) {
  if (rig.width == 0 || rig.height == 0) fail("the camera rig needs the image size");
  if (network) segmenter_ = std::make_unique<Segmenter>(ctx, std::move(*network), options.map.classes, input);
  ids_ = ctx.tensor(DType::u32, {rig.height, rig.width});
}

Pipeline::~Pipeline() = default;

LabelGridView Pipeline::label_view(const std::vector<std::uint32_t>& labels) const {
  const maps::VoxelBox roi = map_.roi();
  const double r = opt_.map.resolution;
  LabelGridView v;
  v.labels = labels;
  v.cells_x = roi.size[0], v.cells_y = roi.size[1];
  v.resolution = r;
  v.x0 = roi.lo[0] * r, v.y0 = roi.lo[1] * r;
  return v;
}

FrameReport Pipeline::process(const Frame& f) {
  const auto t0 = Clock::now();
  const std::size_t pixels = std::size_t{rig_.width} * rig_.height;
  if (!f.bgr.empty() && f.bgr.size() != pixels * 3)
    fail("the camera image has " + std::to_string(f.bgr.size()) + " bytes; the rig's " + std::to_string(rig_.width) +
         " x " + std::to_string(rig_.height) + " BGR image has " + std::to_string(pixels * 3));
  if (!f.labels.empty() && f.labels.size() != pixels)
    fail("the label image has " + std::to_string(f.labels.size()) + " pixels; the rig's image has " +
         std::to_string(pixels));
  if (!std::isfinite(f.yaw)) fail("the heading is not finite");
  // world_from_camera checks the pose (finite, unit quaternion) before anything changes.
  const std::array<double, 12> wc = world_from_camera(rig_, f.pose);

  FrameReport r;
  map_.scroll_to({f.pose.x, f.pose.y, f.pose.z}, opt_.scroll_slack);
  auto t = Clock::now();
  if (!f.points.empty()) r.scan = map_.insert_scan(f.points, f.origins);
  ctx_->finish();
  r.elevation_ms = ms_since(t);

  const std::array<double, 4> whole{0, 0, double(rig_.width), double(rig_.height)};
  if (segmenter_ && !f.bgr.empty()) {
    t = Clock::now();
    const Tensor& logp = segmenter_->run(f.bgr, rig_.width, rig_.height);
    ctx_->finish();
    r.segmentation_ms = ms_since(t);
    t = Clock::now();
    r.projection = map_.insert_logp(logp, rig_, wc, segmenter_->box(rig_.width, rig_.height));
    r.projection_ms = ms_since(t);
    r.labelled = true;
  } else if (!segmenter_ && !f.labels.empty()) {
    t = Clock::now();
    ids_host_.assign(f.labels.begin(), f.labels.end());
    ids_.upload(ids_host_);
    r.projection = map_.insert_ids(ids_, opt_.oracle_confidence, rig_, wc, whole);
    r.projection_ms = ms_since(t);
    r.labelled = true;
  }

  t = Clock::now();
  labels_ = map_.labels();
  r.plan = planner_.plan(label_view(labels_), f.pose.x, f.pose.y, f.yaw);
  r.planning_ms = ms_since(t);
  r.total_ms = ms_since(t0);
  return r;
}

}  // namespace umwelt::trail
