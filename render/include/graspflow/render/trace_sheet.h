// The contact sheet of a trial trace: a grid of frames (start, mid-closing, closed, settled, each
// motion's extreme, end), each the object and the hand as recorded at that step, seen by one
// fixed camera from the side (along the grasp's y axis, perpendicular to the closing axis and
// the approach), with a caption per frame.
#pragma once

#include <string>
#include <vector>

#include "graspflow/dataset/trial_trace.h"
#include "graspflow/render/render.h"

namespace graspflow::render {

struct TraceSheetOptions {
  int frame_width = 320;  // pixels, per frame
  int frame_height = 240;
  int columns = 4;
  double fovy_deg = 40.0;
};

struct SheetFrame {
  int step = 0;       // index into the trace's steps
  std::string label;  // what the frame shows, e.g. "closed", "pitch_up peak"
};

// The steps shown: distinct, in time order. Empty for a trace without steps.
std::vector<SheetFrame> trace_sheet_frames(const dataset::TrialTrace& trace,
                                           const std::vector<std::string>& motions);

// Renders the sheet. A trace without steps (collision, empty: no trial was run) gives one frame
// of the open hand at X_OG.
Image render_trace_sheet(const objects::ObjectModel& object, const dataset::TrialTrace& trace,
                         const Pose& X_OG, const sim::TrialResult& result,
                         const std::vector<std::string>& motions,
                         const TraceSheetOptions& options = {});

}  // namespace graspflow::render
