// The contact sheet of imported objects (`graspflow objects --sheet`): one panel per object, its
// source mesh as the file gave it (concave, open or in pieces, drawn triangle by triangle) beside
// its convex parts, each part in its own colour, both seen by the same camera, with captions
// (the name and the caller's lines; the parts' count). A quick look over a folder for a bad
// decomposition: a part bridging a gap, a lost handle, a filled cavity.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "graspflow/objects/mesh.h"
#include "graspflow/objects/object.h"
#include "graspflow/render/render.h"

namespace graspflow::render {

struct ObjectSheetOptions {
  int frame_width = 256;  // pixels, per half panel (the mesh, then the parts)
  int frame_height = 192;
  int columns = 2;  // panels per row
  double fovy_deg = 35.0;
};

struct ObjectSheetEntry {
  const objects::ObjectModel* object = nullptr;  // its convex parts, in O
  // The source mesh(es) in O (after scaling). Empty, or one MuJoCo will not take: the mesh half
  // shows the parts' union in the source's grey, and says so.
  std::vector<objects::TriangleMesh> source;
  std::string caption;  // lines below the name, e.g. "vol +1.7 %, dev 3.3 mm\nwrapped"
};

// The distinct colour of part p (of a fixed palette of well-separated hues).
Rgba part_color(std::size_t p);

// The sheet: panels in rows of `columns` (fewer if there are fewer panels), each
// 2 frame_width x frame_height; the last row's empty cells are white. Throws for no entries.
Image render_object_sheet(std::span<const ObjectSheetEntry> entries,
                          const ObjectSheetOptions& options = {});

}  // namespace graspflow::render
