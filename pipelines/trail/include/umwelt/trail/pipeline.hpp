#pragma once
// The trail pipeline of thesis 5.3, fed one frame at a time: the frame's lidar
// scan updates the scrolling elevation map, its camera image is segmented (an
// FCN on the device) or taken as given labels (the simulator's oracle), the
// per-pixel log-probabilities are projected onto the map and fused, and the
// reactive planner picks the arc to drive. A ROS node, the `umwelt map trail`
// and `umwelt drive trail` commands all drive it the same way. docs/TRAIL.md.
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "umwelt/context.hpp"
#include "umwelt/export.hpp"
#include "umwelt/nn.hpp"
#include "umwelt/trail/planner.hpp"
#include "umwelt/trail/segmenter.hpp"
#include "umwelt/trail/semantic_map.hpp"

namespace umwelt::trail {

struct PipelineOptions {
  SemanticMapOptions map;
  PlannerConfig planner;
  float oracle_confidence = 0.9f;  // a given label image: this much on the pixel's label
  std::uint32_t scroll_slack = 8;  // cells the vehicle may drift from the map centre before it scrolls
};

// One frame: a lidar revolution and, optionally, the camera image taken at `pose`.
struct Frame {
  Pose pose;                            // the lidar's (vehicle's) pose when the image was taken
  double yaw = 0;                       // the vehicle's heading for planning (radians)
  std::span<const double> points;       // x, y, z triples, world metres
  std::span<const double> origins;      // one triple per point, or one for the scan
  std::span<const std::uint8_t> bgr;    // height x width x 3, or empty
  std::span<const std::uint8_t> labels; // height x width label ids (oracle), or empty
};

struct FrameReport {
  maps::ElevationMap::ScanStats scan{};
  SemanticMap::ProjectionStats projection{};
  bool labelled = false;  // an image (or label image) was projected
  Plan plan;
  // Wall time of each step, milliseconds (each waited on, so they add up).
  double elevation_ms = 0, segmentation_ms = 0, projection_ms = 0, planning_ms = 0, total_ms = 0;
};

class UMWELT_API Pipeline {
 public:
  // Without a network the frames' label images are projected (oracle labels).
  Pipeline(Context& ctx, const CameraRig& rig, const maps::WorldPoint& start, const PipelineOptions& options = {},
           std::optional<nn::Graph> network = std::nullopt, const SegmenterInput& input = {});
  ~Pipeline();

  FrameReport process(const Frame& frame);

  const SemanticMap& map() const { return map_; }
  SemanticMap& map() { return map_; }
  const ArcPlanner& planner() const { return planner_; }
  bool segments() const { return segmenter_ != nullptr; }
  // The label map over the ROI as the planner reads it (labels() of map()).
  LabelGridView label_view(const std::vector<std::uint32_t>& labels) const;

 private:
  Context* ctx_;
  CameraRig rig_;
  PipelineOptions opt_;
  SemanticMap map_;
  ArcPlanner planner_;
  std::unique_ptr<Segmenter> segmenter_;
  Tensor ids_;
  std::vector<std::uint32_t> ids_host_, labels_;
};

}  // namespace umwelt::trail
