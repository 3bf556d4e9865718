#include "graspflow/render/trace_sheet.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "graspflow/core/error.h"
#include "graspflow/objects/grasp_frame.h"

namespace graspflow::render {
namespace {

// How far the hand is from a reference pose: metres plus 0.1 m per radian, to find a leg's peak
// whether it translates or turns.
double hand_offset(const Pose& a, const Pose& b) {
  const Pose delta = a.inverse() * b;
  return delta.translation().norm() + 0.1 * Eigen::AngleAxisd(delta.linear()).angle();
}

// The camera: looks along the grasp's y axis (the side whose view shows both pads and the gap),
// from above rather than below, at the hand and the object over the frames, fitted to their
// extent across the view and leaving the top for the caption.
CameraSpec sheet_camera(const objects::ObjectModel& object, const dataset::TrialTrace& trace,
                        const std::vector<int>& steps, const Pose& X_OG,
                        const TraceSheetOptions& o) {
  Vec3 forward = X_OG.linear().col(1);
  if (forward.z() > 0) forward = -forward;
  const Eigen::AlignedBox3d object_box = object.bounds();
  // The palm's corners and the fingertips bound the hand.
  const std::vector<Vec3> hand_points{{0.1, 0, 0},
                                      {-0.1, 0, 0},
                                      {0.1, 0, grasp_frame::kFingerMountZ},
                                      {-0.1, 0, grasp_frame::kFingerMountZ},
                                      {0.04, 0, grasp_frame::kFingertipZ},
                                      {-0.04, 0, grasp_frame::kFingertipZ}};
  std::vector<Vec3> points;
  Eigen::AlignedBox3d box;
  auto add_state = [&](const Pose& X_WG, const Pose& X_WO) {
    for (const Vec3& p : hand_points) points.push_back(X_WG * p);
    for (int c = 0; c < 8; ++c)
      points.push_back(X_WO * object_box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c)));
  };
  if (steps.empty()) add_state(X_OG, Pose::Identity());
  for (int s : steps)
    add_state(trace.X_WG[static_cast<std::size_t>(s)], trace.X_WO[static_cast<std::size_t>(s)]);
  for (const Vec3& p : points) box.extend(p);
  // MuJoCo's free camera keeps world z up; looking straight down any up will do.
  Vec3 up = Vec3::UnitZ() - forward.z() * forward;
  up = up.norm() > 1e-3 ? up.normalized() : Vec3::UnitX();
  const Vec3 right = forward.cross(up);
  const Vec3 centre = box.center();
  double half_right = 1e-3, half_up = 1e-3, half_depth = 0;
  for (const Vec3& p : points) {
    half_right = std::max(half_right, std::abs((p - centre).dot(right)));
    half_up = std::max(half_up, std::abs((p - centre).dot(up)));
    half_depth = std::max(half_depth, std::abs((p - centre).dot(forward)));
  }
  const double tan_half = std::tan(0.5 * o.fovy_deg * std::numbers::pi / 180);
  const double aspect = static_cast<double>(o.frame_width) / o.frame_height;
  constexpr double kCaptionShare = 0.3;  // of the frame's height, at the top
  const double view_half_up = std::max(half_up / (1 - kCaptionShare), half_right / aspect) * 1.08;
  CameraSpec camera;
  camera.lookat = centre + kCaptionShare * view_half_up * up;
  camera.azimuth_deg = std::atan2(forward.y(), forward.x()) * 180 / std::numbers::pi;
  camera.elevation_deg = std::asin(std::clamp(forward.z(), -1.0, 1.0)) * 180 / std::numbers::pi;
  camera.fovy_deg = o.fovy_deg;
  camera.width = o.frame_width;
  camera.height = o.frame_height;
  // Perspective: the nearest points must fit too.
  camera.distance_m = view_half_up / tan_half + half_depth;
  return camera;
}

}  // namespace

std::vector<SheetFrame> trace_sheet_frames(const dataset::TrialTrace& trace,
                                           const std::vector<std::string>& motions) {
  std::vector<SheetFrame> frames;
  const int n = static_cast<int>(trace.steps());
  if (n == 0) return frames;
  auto add = [&](int step, std::string label) {
    if (step < 0 || step >= n) return;
    if (!frames.empty() && frames.back().step >= step) return;  // keeps them distinct, in order
    frames.push_back({step, std::move(label)});
  };
  const int closed = trace.last_step_of(sim::TrialPhase::kClosing);
  const int settled = trace.last_step_of(sim::TrialPhase::kSettling);
  add(0, "start");
  add(closed / 2, "closing");
  add(closed, "closed");
  add(settled, "settled");
  const int reference = settled >= 0 ? settled : closed;
  for (std::size_t m = 0; m < motions.size(); ++m) {
    int peak = -1;
    double farthest = -1;
    for (int s = 0; s < n; ++s) {
      if (trace.motion[static_cast<std::size_t>(s)] != static_cast<int>(m)) continue;
      const double offset = hand_offset(trace.X_WG[static_cast<std::size_t>(reference)],
                                        trace.X_WG[static_cast<std::size_t>(s)]);
      if (offset > farthest) {
        farthest = offset;
        peak = s;
      }
    }
    add(peak, motions[m] + " peak");
  }
  if (frames.back().step == n - 1)
    frames.back().label += ", end";
  else
    add(n - 1, "end");
  return frames;
}

Image render_trace_sheet(const objects::ObjectModel& object, const dataset::TrialTrace& trace,
                         const Pose& X_OG, const sim::TrialResult& result,
                         const std::vector<std::string>& motions, const TraceSheetOptions& o) {
  if (o.frame_width <= 0 || o.frame_height <= 0 || o.columns <= 0)
    fail("render_trace_sheet", "frame size {}x{} and columns {} must be positive", o.frame_width,
         o.frame_height, o.columns);
  const std::vector<SheetFrame> frames = trace_sheet_frames(trace, motions);
  std::vector<int> steps;
  for (const SheetFrame& f : frames) steps.push_back(f.step);
  RenderSceneOptions scene;
  scene.max_width = o.frame_width;
  scene.max_height = o.frame_height;
  scene.movable_object = true;
  scene.max_overlay_geoms = static_cast<int>(open_hand_boxes().size()) + 16;
  OffscreenRenderer renderer(object, scene);
  const CameraSpec camera = sheet_camera(object, trace, steps, X_OG, o);
  const Rgba neutral{0.3f, 0.55f, 0.95f, 0.5f};
  const Rgba verdict = result.held() ? Rgba{0.1f, 0.8f, 0.1f, 0.5f} : Rgba{0.9f, 0.1f, 0.1f, 0.5f};
  const std::string outcome = sim::outcome_name(result.outcome);

  std::vector<Image> images;
  if (frames.empty()) {
    HandOverlay hand;
    hand.X_OG = X_OG;
    hand.color = verdict;
    renderer.set_object_pose(Pose::Identity());
    images.push_back(renderer.render(camera, std::span(&hand, 1),
                                     fmt::format("{}: not simulated\n(geometric check)", outcome)));
  }
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto s = static_cast<std::size_t>(frames[i].step);
    const bool last = i + 1 == frames.size();
    HandOverlay hand;
    hand.X_OG = trace.X_WG[s];
    hand.finger_opening_m = trace.finger_opening_m[s];
    hand.color = last ? verdict : neutral;
    renderer.set_object_pose(trace.X_WO[s]);
    std::string caption =
        fmt::format("{} ({})\nt {:.3f} s, width {:.1f} mm\npads {:.0f} / {:.0f} N", frames[i].label,
                    sim::trial_phase_name(static_cast<sim::TrialPhase>(trace.phase[s])),
                    trace.time_s[s], 1000 * trace.finger_width_m(s), trace.pad_normal_force_n[s][0],
                    trace.pad_normal_force_n[s][1]);
    if (last) caption += "\noutcome: " + outcome;
    images.push_back(renderer.render(camera, std::span(&hand, 1), caption));
  }
  return tile_images(images, std::min<int>(o.columns, static_cast<int>(images.size())));
}

}  // namespace graspflow::render
