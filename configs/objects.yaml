# The built-in object set (graspflow objects). Holds exactly the defaults of
# graspflow::sim::ObjectSetConfig (a test checks it).
seed: 0
# The last unseen_per_category instances of each category are held out for benchmarks.
instances_per_category: 20
unseen_per_category: 2
density_kg_m3: 150  # ACRONYM's
friction: 1
categories: [mug, hammer, bottle, box, cylinder, scissors, spatula, fork, pan, bowl]
# How meshes are imported: graspflow objects --mesh FILE and --meshes DIR (docs/mesh-import.md,
# "Mesh collections"). Command-line options of the same names override these.
import:
  convex_tolerance: 0.01       # a mesh whose hull exceeds its volume by at most this is one part
  deviation_samples: 20000     # surface points of the reported deviation
  min_size_m: 0.005            # largest extent after scaling, m
  max_size_m: 2
  max_file_mb: 512             # limits that keep one bad mesh from stalling a collection
  max_triangles: 2000000
  timeout_s: 300               # --meshes: each mesh's import (a child process) is killed after
  max_memory_mb: 4096          # --meshes: an allocation past this fails (out_of_memory)
  max_hull_vertices: 64        # per convex part (V-HACD's default)
  repair: true                 # close open meshes (CGAL; true = close, false = off) ...
  repair_options:
    max_filled_area_fraction: 0.2  # ... when the holes' filling is at most this share of the area
  # repair: wrap: CGAL's alpha wrap of any mesh, m after scaling (docs/mesh-import.md, "Wrap"):
  wrap_options:
    alpha_m: 0.0015            # keeps a 3 mm wall and a 6 mm rod; gaps over 3 mm stay open
    offset_m: 0.0002           # a fifth of a finger pad's ~1 mm contact tolerance
  unseen_fraction: 0.1         # --meshes: share of each category held out where the table says nothing
  decomposition:               # a non-convex closed mesh into convex parts (decompose_convex)
    resolution: 64
    target_volume_error: 0.02
    target_surface_deviation_m: 0.002
    deviation_samples_per_part: 400
    max_parts: 64
