#include "graspflow/objects/mesh_import.h"

#include <assimp/fast_atof.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <new>
#include <optional>
#include <set>
#include <sstream>

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/error.h"
#include "graspflow/core/rng.h"
#include "graspflow/objects/surface_distance.h"

namespace graspflow::objects {

namespace {

// Throws MeshImportError("<where>: <message>") of the given kind.
template <class... Args>
[[noreturn]] void refuse(MeshFailure failure, std::string_view where,
                         fmt::format_string<Args...> format, Args&&... args) {
  throw MeshImportError(
      failure, fmt::format("{}: {}", where, fmt::format(format, std::forward<Args>(args)...)));
}

// Collects the meshes under `node`, applying the accumulated node transforms.
// `collapsed` counts the triangles lost because scaling and rounding merged their corners.
void collect(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent, double scale,
             const std::filesystem::path& file, std::vector<NamedMesh>& out,
             std::set<std::string>& names, std::size_t& collapsed) {
  const aiMatrix4x4 X = parent * node->mTransformation;
  for (unsigned i = 0; i < node->mNumMeshes; ++i) {
    const aiMesh* m = scene->mMeshes[node->mMeshes[i]];
    if (!(m->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;  // points and lines
    std::string name = m->mName.length ? m->mName.C_Str() : node->mName.C_Str();
    if (name.empty()) name = "mesh";
    for (int k = 1; names.count(name); ++k) name = fmt::format("{}_{}", name, k);
    names.insert(name);

    NamedMesh named{name, {}};
    // Weld identical positions: formats such as STL, or OBJ with per-face normals, repeat them.
    std::map<std::array<double, 3>, int> index;
    std::vector<int> remap(m->mNumVertices);
    for (unsigned v = 0; v < m->mNumVertices; ++v) {
      const aiVector3D p = X * m->mVertices[v];
      const Vec3 q = round_to_file_precision(scale * Vec3(p.x, p.y, p.z));
      if (!q.allFinite())
        refuse(MeshFailure::kDegenerate, file.string(),
               "mesh '{}': vertex {} has NaN or infinite coordinates", name, v);
      auto [it, inserted] =
          index.emplace(std::array{q.x(), q.y(), q.z()}, int(named.mesh.vertices.size()));
      if (inserted) named.mesh.vertices.push_back(q);
      remap[v] = it->second;
    }
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
      const aiFace& face = m->mFaces[f];
      if (face.mNumIndices != 3) continue;
      const Eigen::Vector3i t(remap[face.mIndices[0]], remap[face.mIndices[1]],
                              remap[face.mIndices[2]]);
      if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {  // collapsed by welding
        ++collapsed;
        continue;
      }
      named.mesh.triangles.push_back(t);
    }
    if (!named.mesh.empty()) out.push_back(std::move(named));
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c)
    collect(scene, node->mChildren[c], X, scale, file, out, names, collapsed);
}

}  // namespace

namespace {
// For assimp's parser template: its default exception type is not exported by Debian's library.
struct ParseError : std::runtime_error {
  template <class... Args>
  explicit ParseError(Args&&...) : std::runtime_error("cannot parse a number") {}
};
}  // namespace

namespace {
// x as assimp's OBJ exporter prints it (classic locale, precision 9) and its parser reads it.
float written_and_read(float x) {
  std::ostringstream text;
  text.imbue(std::locale::classic());
  text.precision(9);
  text << x;
  float parsed = 0;
  Assimp::fast_atoreal_move<float, ParseError>(text.str().c_str(), parsed);
  return parsed;
}
}  // namespace

double round_to_file_precision(double x) {
  if (!std::isfinite(x)) return x;
  // Below a nanometre is zero: assimp's parser does not read such tiny values back exactly.
  if (std::abs(x) < 1e-9) return 0.0;
  // The parser is not correctly rounded: some floats (measured: coordinates of 1e-5 to 1e-4 m)
  // read back one ulp away, so a value rounded once changed again when its object was written
  // and read, and the geometry hash with it. The result must read back as itself: follow
  // write-and-read to its fixed point (the first step is the old rounding, so values that were
  // already stable do not change)...
  float v = written_and_read(float(x));
  for (int step = 0; step < 8; ++step) {
    const float again = written_and_read(v);
    if (again == v) return v;
    v = again;
  }
  // ... or, should it cycle, the stable float nearest to x.
  const float start = float(x);
  float below = start, above = start;
  for (int ulps = 0; ulps < 64; ++ulps) {
    if (written_and_read(below) == below) return below;
    if (written_and_read(above) == above) return above;
    below = std::nextafter(below, -std::numeric_limits<float>::infinity());
    above = std::nextafter(above, std::numeric_limits<float>::infinity());
  }
  fail("round_to_file_precision", "no float near {} reads back as itself", x);
}

Vec3 round_to_file_precision(const Vec3& v) {
  return {round_to_file_precision(v.x()), round_to_file_precision(v.y()),
          round_to_file_precision(v.z())};
}

std::vector<NamedMesh> read_mesh_file(const std::filesystem::path& file, double scale) {
  std::error_code ec;
  if (!std::filesystem::exists(file, ec))
    refuse(MeshFailure::kUnreadable, file.string(), "file does not exist");
  if (!std::filesystem::is_regular_file(file, ec))
    refuse(MeshFailure::kUnreadable, file.string(), "not a regular file");
  if (!(std::isfinite(scale) && scale > 0))
    fail(file.string(), "scale must be a positive finite number, got {}", scale);
  Assimp::Importer importer;
  const aiScene* scene =
      importer.ReadFile(file.string(), aiProcess_Triangulate | aiProcess_SortByPType);
  // Assimp turns an allocation failure (a header claiming billions of vertices, under a memory
  // limit) into an error string; it is an out-of-memory, not an unreadable file.
  if (scene == nullptr &&
      std::string(importer.GetErrorString()).find("bad_alloc") != std::string::npos)
    throw std::bad_alloc();
  if (scene == nullptr || scene->mRootNode == nullptr)
    refuse(MeshFailure::kUnreadable, file.string(), "cannot read mesh: {}",
           importer.GetErrorString());
  std::vector<NamedMesh> meshes;
  std::set<std::string> names;
  std::size_t collapsed = 0;
  collect(scene, scene->mRootNode, aiMatrix4x4(), scale, file, meshes, names, collapsed);
  if (meshes.empty() && collapsed > 0)
    refuse(MeshFailure::kDegenerate, file.string(),
           "all {} triangles collapse to points after scaling by {} (coordinates are kept to a "
           "nanometre and float precision): wrong scale or units?",
           collapsed, scale);
  if (meshes.empty())
    refuse(MeshFailure::kEmpty, file.string(), "contains no triangles (empty mesh)");
  return meshes;
}

std::string export_meshes(std::span<const NamedMesh> meshes, const std::string& format) {
  // aiScene frees everything it points to.
  auto scene = std::make_unique<aiScene>();
  scene->mRootNode = new aiNode("object");
  scene->mNumMaterials = 1;
  scene->mMaterials = new aiMaterial* [1] { new aiMaterial() };
  scene->mNumMeshes = static_cast<unsigned>(meshes.size());
  scene->mMeshes = new aiMesh*[meshes.size()];
  scene->mRootNode->mNumChildren = static_cast<unsigned>(meshes.size());
  scene->mRootNode->mChildren = new aiNode*[meshes.size()];
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    const TriangleMesh& mesh = meshes[i].mesh;
    auto* m = new aiMesh();
    scene->mMeshes[i] = m;
    m->mName = aiString(meshes[i].name);
    m->mMaterialIndex = 0;
    m->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
    m->mNumVertices = static_cast<unsigned>(mesh.vertices.size());
    m->mVertices = new aiVector3D[mesh.vertices.size()];
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
      const Vec3& p = mesh.vertices[v];
      m->mVertices[v] = aiVector3D(float(p.x()), float(p.y()), float(p.z()));
    }
    m->mNumFaces = static_cast<unsigned>(mesh.triangles.size());
    m->mFaces = new aiFace[mesh.triangles.size()];
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
      aiFace& face = m->mFaces[f];
      face.mNumIndices = 3;
      face.mIndices = new unsigned[3];
      for (int k = 0; k < 3; ++k) face.mIndices[k] = static_cast<unsigned>(mesh.triangles[f][k]);
    }
    auto* node = new aiNode(meshes[i].name);
    node->mParent = scene->mRootNode;
    node->mNumMeshes = 1;
    node->mMeshes = new unsigned[1]{static_cast<unsigned>(i)};
    scene->mRootNode->mChildren[i] = node;
  }
  Assimp::Exporter exporter;
  const aiExportDataBlob* blob = exporter.ExportToBlob(scene.get(), format);
  if (blob == nullptr)
    fail("export_meshes", "assimp cannot export '{}': {}", format, exporter.GetErrorString());
  if (blob->next != nullptr)  // e.g. text glTF and its .bin: the pieces could not find each other
    fail("export_meshes", "format '{}' writes several files; use a single-file format", format);
  return std::string(static_cast<const char*>(blob->data), blob->size);
}

void write_mesh_file(std::span<const NamedMesh> meshes, const std::filesystem::path& file,
                     const std::string& format) {
  write_file_atomically(file, export_meshes(meshes, format));
}

// --- convex decomposition ---------------------------------------------------------------------

namespace {

struct Interval {
  double a, b;
};

// Rays along the coordinate axes, the only ones the decomposition casts: a triangle's bounding
// box rejects it with a few comparisons, which keeps large meshes affordable.
class AxisRays {
 public:
  explicit AxisRays(const TriangleMesh& mesh) : mesh_(mesh), bounds_(mesh.bounds()) {
    for (const auto& t : mesh.triangles) {
      Eigen::AlignedBox3d b;
      for (int k = 0; k < 3; ++k) b.extend(mesh.vertices[t[k]]);
      boxes_.push_back(b);
    }
    // Per axis, a kBins x kBins grid over the two other coordinates listing the triangles
    // whose boxes overlap each bin: a ray only visits its bin.
    for (int axis = 0; axis < 3; ++axis) {
      bins_[axis].resize(kBins * kBins);
      for (std::size_t i = 0; i < boxes_.size(); ++i) {
        const auto [u0, v0] = bin_of(boxes_[i].min(), axis);
        const auto [u1, v1] = bin_of(boxes_[i].max(), axis);
        for (int a = u0; a <= u1; ++a)
          for (int b = v0; b <= v1; ++b) bins_[axis][a * kBins + b].push_back(int(i));
      }
    }
  }
  const std::vector<Eigen::AlignedBox3d>& boxes() const { return boxes_; }
  // Sorted distances (> 0) at which the ray from p along +axis crosses the mesh.
  std::vector<double> hits(const Vec3& p, int axis) const {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    std::vector<double> out;
    const auto [bu_, bv_] = bin_of(p, axis);
    for (const int i : bins_[axis][bu_ * kBins + bv_]) {
      const Eigen::AlignedBox3d& b = boxes_[std::size_t(i)];
      if (p[u] < b.min()[u] || p[u] > b.max()[u] || p[v] < b.min()[v] || p[v] > b.max()[v] ||
          b.max()[axis] < p[axis])
        continue;
      // Moller-Trumbore with dir = e_axis.
      const auto& t = mesh_.triangles[std::size_t(i)];
      const Vec3& a = mesh_.vertices[t[0]];
      const Vec3 e1 = mesh_.vertices[t[1]] - a, e2 = mesh_.vertices[t[2]] - a;
      const Vec3 q = Vec3::Unit(axis).cross(e2);
      const double det = e1.dot(q);
      if (std::abs(det) < 1e-30) continue;
      const Vec3 s = p - a;
      const double bu = s.dot(q) / det;
      if (bu < 0 || bu > 1) continue;
      const Vec3 r = s.cross(e1);
      const double bv = r[axis] / det;
      if (bv < 0 || bu + bv > 1) continue;
      const double d = e2.dot(r) / det;
      if (d > 1e-12) out.push_back(d);
    }
    std::sort(out.begin(), out.end());
    return out;
  }
  // Inside by the parity along +x, +y, +z, by majority.
  bool contains(const Vec3& p) const {
    int votes = 0;
    for (int axis = 0; axis < 3; ++axis) votes += hits(p, axis).size() % 2;
    return votes >= 2;
  }

 private:
  static constexpr int kBins = 48;
  std::pair<int, int> bin_of(const Vec3& p, int axis) const {
    auto bin = [&](int c) {
      const double f = (p[c] - bounds_.min()[c]) / std::max(bounds_.sizes()[c], 1e-300);
      return std::clamp(int(f * kBins), 0, kBins - 1);
    };
    return {bin((axis + 1) % 3), bin((axis + 2) % 3)};
  }
  const TriangleMesh& mesh_;
  Eigen::AlignedBox3d bounds_;
  std::vector<Eigen::AlignedBox3d> boxes_;
  std::array<std::vector<std::vector<int>>, 3> bins_;
};

// The solid sampled by rays along +x on a square grid of rows in (y, z): exact along x.
class Scanlines {
 public:
  Scanlines(const TriangleMesh& mesh, const AxisRays& rays, int resolution) {
    box_ = mesh.bounds();
    const Vec3 extent = box_.sizes();
    h_ = extent.maxCoeff() / resolution;
    ny_ = std::max(1, int(std::ceil(extent.y() / h_)));
    nz_ = std::max(1, int(std::ceil(extent.z() / h_)));
    rows_.resize(std::size_t(ny_) * nz_);
    const double x_start = box_.min().x() - 0.5 * extent.x() - h_;
    for (int j = 0; j < ny_; ++j)
      for (int k = 0; k < nz_; ++k) {
        // Off-centre by a small generic amount so rows miss the edges of grid-aligned meshes;
        // retried elsewhere in the row's square if the hit count is odd (a grazed edge).
        for (int attempt = 0; attempt < 4; ++attempt) {
          const double jitter = 0.0137 + 0.0911 * attempt;
          const Vec3 origin(x_start, y_of(j) + jitter * h_, z_of(k) + 0.7 * jitter * h_);
          const std::vector<double> hits = rays.hits(origin, 0);
          if (hits.size() % 2 != 0) continue;
          auto& row = rows_[index(j, k)];
          for (std::size_t i = 0; i + 1 < hits.size(); i += 2)
            row.push_back({x_start + hits[i], x_start + hits[i + 1]});
          break;
        }
      }
  }
  double h() const { return h_; }
  int ny() const { return ny_; }
  int nz() const { return nz_; }
  const Eigen::AlignedBox3d& box() const { return box_; }
  double y_bound(int j) const { return box_.min().y() + j * h_; }
  double z_bound(int k) const { return box_.min().z() + k * h_; }
  // Volume of the solid in x [x0, x1] over rows [j0, j1) x [k0, k1).
  double volume(double x0, double x1, int j0, int j1, int k0, int k1) const {
    double length = 0;
    for (int j = j0; j < j1; ++j)
      for (int k = k0; k < k1; ++k)
        for (const Interval& in : rows_[index(j, k)])
          length += std::max(0.0, std::min(in.b, x1) - std::max(in.a, x0));
    return length * h_ * h_;
  }

 private:
  double y_of(int j) const { return box_.min().y() + (j + 0.5) * h_; }
  double z_of(int k) const { return box_.min().z() + (k + 0.5) * h_; }
  std::size_t index(int j, int k) const { return std::size_t(j) * nz_ + k; }
  Eigen::AlignedBox3d box_;
  double h_ = 0;
  int ny_ = 0, nz_ = 0;
  std::vector<std::vector<Interval>> rows_;
};

struct Cell {
  double x0, x1;
  int j0, j1, k0, k1;
};

// Clips a convex polygon to the half-space s * (p[axis] - c) <= 0.
std::vector<Vec3> clip(const std::vector<Vec3>& poly, int axis, double c, double s) {
  std::vector<Vec3> out;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Vec3& p = poly[i];
    const Vec3& q = poly[(i + 1) % poly.size()];
    const double dp = s * (p[axis] - c), dq = s * (q[axis] - c);
    if (dp <= 0) out.push_back(p);
    if ((dp < 0 && dq > 0) || (dp > 0 && dq < 0)) out.push_back(p + (q - p) * (dp / (dp - dq)));
  }
  return out;
}

double polygon_area(const std::vector<Vec3>& poly) {
  Vec3 twice = Vec3::Zero();
  for (std::size_t i = 1; i + 1 < poly.size(); ++i)
    twice += (poly[i] - poly[0]).cross(poly[i + 1] - poly[0]);
  return 0.5 * twice.norm();
}

class Decomposer {
 public:
  Decomposer(const TriangleMesh& mesh, const DecompositionOptions& options)
      : mesh_(mesh),
        options_(options),
        rays_(mesh),
        scan_(mesh, rays_, options.resolution),
        surface_(mesh) {}

  struct Piece {
    Cell cell;
    std::optional<TriangleMesh> hull;
    double hull_volume = 0, solid_volume = 0;
    double deviation = 0;  // m, of the hull's faces off the cell's cuts from the mesh's surface
    double excess() const { return hull_volume - solid_volume; }
  };

  // Largest distance from the mesh's surface of sampled points of the piece's hull, faces lying
  // in one of the cell's cut planes left out (a neighbour's hull covers them, or they are
  // counted by the volume error). A long hull across a bend can hide a bulge of several
  // millimetres in a small volume: this catches it.
  double deviation_of(const Piece& piece) {
    if (!piece.hull) return 0;
    const TriangleMesh& hull = *piece.hull;
    const Cell& c = piece.cell;
    const double eps = 1e-7 * scan_.box().sizes().maxCoeff();
    std::vector<std::pair<int, double>> cuts;  // (axis, coordinate) of the cell's cut planes
    if (c.x0 > root_.x0) cuts.push_back({0, c.x0});
    if (c.x1 < root_.x1) cuts.push_back({0, c.x1});
    if (c.j0 > root_.j0) cuts.push_back({1, scan_.y_bound(c.j0)});
    if (c.j1 < root_.j1) cuts.push_back({1, scan_.y_bound(c.j1)});
    if (c.k0 > root_.k0) cuts.push_back({2, scan_.z_bound(c.k0)});
    if (c.k1 < root_.k1) cuts.push_back({2, scan_.z_bound(c.k1)});
    TriangleMesh outer;
    outer.vertices = hull.vertices;
    for (const auto& t : hull.triangles) {
      const bool on_cut = std::any_of(cuts.begin(), cuts.end(), [&](const auto& cut) {
        for (int k = 0; k < 3; ++k)
          if (std::abs(hull.vertices[t[k]][cut.first] - cut.second) > eps) return false;
        return true;
      });
      if (!on_cut) outer.triangles.push_back(t);
    }
    Rng rng(0, {deviation_stream_++});
    double worst = 0;
    for (const SurfaceSample& s :
         sample_surface(outer, std::size_t(options_.deviation_samples_per_part), rng))
      worst = std::max(worst, surface_.distance(s.point));
    return worst;
  }

  Eigen::AlignedBox3d cell_box(const Cell& c) const {
    return {Vec3(c.x0, scan_.y_bound(c.j0), scan_.z_bound(c.k0)),
            Vec3(c.x1, scan_.y_bound(c.j1), scan_.z_bound(c.k1))};
  }

  Piece make_piece(const Cell& c) const {
    Piece piece{c, std::nullopt, 0, scan_.volume(c.x0, c.x1, c.j0, c.j1, c.k0, c.k1)};
    const Eigen::AlignedBox3d box = cell_box(c);
    std::vector<Vec3> points;
    // Vertices of (solid ∩ cell): the mesh clipped to the cell, the cell's corners inside the
    // solid and the points where the cell's edges cross the mesh.
    const double eps = 1e-9 * scan_.box().sizes().maxCoeff();
    const double min_area = 1e-12 * scan_.box().sizes().squaredNorm();
    std::vector<char> used(mesh_.vertices.size(), 0);
    for (std::size_t t = 0; t < mesh_.triangles.size(); ++t) {
      if (!box.intersects(rays_.boxes()[t])) continue;
      // A face lying in one of the cell's planes belongs to the cell only if the solid is on
      // the cell's side of it; otherwise it would add a flap of the neighbouring cell's solid.
      if (lies_in_face_of_other_side(int(t), box, eps)) continue;
      const Eigen::AlignedBox3d& tb = rays_.boxes()[t];
      if ((tb.min().array() > box.min().array()).all() &&
          (tb.max().array() < box.max().array()).all()) {
        for (int k = 0; k < 3; ++k) used[std::size_t(mesh_.triangles[t][k])] = 1;  // once each
        continue;
      }
      std::vector<Vec3> poly{mesh_.vertices[mesh_.triangles[t][0]],
                             mesh_.vertices[mesh_.triangles[t][1]],
                             mesh_.vertices[mesh_.triangles[t][2]]};
      for (int axis = 0; axis < 3 && !poly.empty(); ++axis) {
        poly = clip(poly, axis, box.max()[axis], 1.0);
        if (!poly.empty()) poly = clip(poly, axis, box.min()[axis], -1.0);
      }
      // A triangle that only touches the cell clips to a segment or point on its boundary: not
      // part of the solid inside the cell.
      if (poly.size() < 3 || polygon_area(poly) <= min_area) continue;
      points.insert(points.end(), poly.begin(), poly.end());
    }
    for (std::size_t v = 0; v < used.size(); ++v)
      if (used[v]) points.push_back(mesh_.vertices[v]);
    for (int i = 0; i < 8; ++i) {
      const Vec3 corner = box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(i));
      // Tested a hair inside the cell: a corner on the mesh's surface counts only if the solid
      // continues into the cell.
      if (rays_.contains(corner + 1e-6 * (box.center() - corner))) points.push_back(corner);
    }
    for (int axis = 0; axis < 3; ++axis)
      for (int i = 0; i < 8; ++i) {
        if (i & (1 << axis)) continue;  // edges from corners with the low coordinate on axis
        const Vec3 from = box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(i));
        const double length = box.sizes()[axis];
        // Cast a hair inside the cell: an edge that only grazes the solid (along a face the
        // solid lies beyond) must not add points; a true crossing moves by ~1e-7 of the size.
        Vec3 inside = from;
        for (int c = 0; c < 3; ++c)
          if (c != axis) inside[c] += (i & (1 << c) ? -1.0 : 1.0) * 1e-7 * box.sizes()[c];
        for (double d : rays_.hits(inside, axis))
          if (d <= length) points.push_back(from + d * Vec3::Unit(axis));
      }
    if (points.size() >= 4) {
      try {
        piece.hull = convex_hull(points);
        piece.hull_volume = mass_properties(*piece.hull, 1.0).volume_m3;
      } catch (const Error&) {
        piece.hull.reset();  // flat: the solid only touches this cell
      }
    }
    return piece;
  }

  bool lies_in_face_of_other_side(int t, const Eigen::AlignedBox3d& box, double eps) const {
    const auto& tri = mesh_.triangles[std::size_t(t)];
    for (int axis = 0; axis < 3; ++axis)
      for (int side = 0; side < 2; ++side) {
        const double c = side ? box.max()[axis] : box.min()[axis];
        bool in_plane = true;
        for (int k = 0; k < 3; ++k)
          in_plane = in_plane && std::abs(mesh_.vertices[tri[k]][axis] - c) <= eps;
        if (!in_plane) continue;
        const double n = triangle_normal(mesh_, t)[axis];
        // The cell's outward normal on this face is +axis (max side) or -axis (min side).
        return side ? n < 0 : n > 0;
      }
    return false;
  }

  // Candidate cuts of a cell: (axis, position). x positions are exact; y and z snap to rows.
  std::vector<std::pair<int, double>> candidates(const Cell& c) const {
    std::vector<std::pair<int, double>> out;
    const Eigen::AlignedBox3d box = cell_box(c);
    std::array<std::set<double>, 3> from_vertices;
    for (const Vec3& v : mesh_.vertices)
      if (box.contains(v))
        for (int axis = 0; axis < 3; ++axis) from_vertices[axis].insert(v[axis]);
    // Longest axis first, its midpoint first: ties go to the balanced cut.
    std::array<int, 3> axes{0, 1, 2};
    std::sort(axes.begin(), axes.end(),
              [&](int a, int b) { return box.sizes()[a] > box.sizes()[b]; });
    for (int axis : axes) {
      std::vector<double> positions{box.center()[axis]};
      for (double f : {0.25, 0.75}) positions.push_back(box.min()[axis] + f * box.sizes()[axis]);
      const std::vector<double> vs(from_vertices[axis].begin(), from_vertices[axis].end());
      const std::size_t step = std::max<std::size_t>(1, vs.size() / 8);
      for (std::size_t i = 0; i < vs.size(); i += step) positions.push_back(vs[i]);
      for (double p : positions) {
        if (axis == 0) {
          if (p > c.x0 + 0.25 * scan_.h() && p < c.x1 - 0.25 * scan_.h()) out.push_back({0, p});
        } else {
          const double lo = axis == 1 ? scan_.y_bound(0) : scan_.z_bound(0);
          const int row = int(std::lround((p - lo) / scan_.h()));
          const int r0 = axis == 1 ? c.j0 : c.k0, r1 = axis == 1 ? c.j1 : c.k1;
          if (row > r0 && row < r1) out.push_back({axis, double(row)});
        }
      }
    }
    std::vector<std::pair<int, double>> unique;
    for (const auto& cand : out)
      if (std::find(unique.begin(), unique.end(), cand) == unique.end()) unique.push_back(cand);
    return unique;
  }

  static std::pair<Cell, Cell> split(const Cell& c, int axis, double at) {
    Cell a = c, b = c;
    if (axis == 0) {
      a.x1 = b.x0 = at;
    } else if (axis == 1) {
      a.j1 = b.j0 = int(at);
    } else {
      a.k1 = b.k0 = int(at);
    }
    return {a, b};
  }

  std::vector<TriangleMesh> run(double mesh_volume) {
    const Eigen::AlignedBox3d& b = scan_.box();
    // The x range is widened slightly so the mesh's extreme faces lie strictly inside.
    const double pad = 1e-9 * b.sizes().maxCoeff();
    root_ = {b.min().x() - pad, b.max().x() + pad, 0, scan_.ny(), 0, scan_.nz()};
    std::vector<Piece> pieces{make_piece(root_)};
    pieces[0].deviation = deviation_of(pieces[0]);
    std::vector<bool> final_piece{false};
    auto part_count = [&] {
      return std::count_if(pieces.begin(), pieces.end(), [](const Piece& p) { return p.hull; });
    };
    // Bounded: a cut may leave the part count unchanged (one side empty).
    for (int iteration = 0; iteration < 8 * options_.max_parts && part_count() < options_.max_parts;
         ++iteration) {
      // The piece farthest from the surface while some piece is above the deviation target
      // (a grasp touches the surface: that error matters first), then the one with the largest
      // excess volume while the total is above target.
      double total_excess = 0;
      int worst = -1, farthest = -1;
      for (std::size_t i = 0; i < pieces.size(); ++i) {
        if (!pieces[i].hull) continue;
        total_excess += std::max(0.0, pieces[i].excess());
        if (final_piece[i]) continue;
        if (worst < 0 || pieces[i].excess() > pieces[worst].excess()) worst = int(i);
        if (pieces[i].deviation > options_.target_surface_deviation_m &&
            (farthest < 0 || pieces[i].deviation > pieces[farthest].deviation))
          farthest = int(i);
      }
      if (farthest >= 0)
        worst = farthest;
      else if (total_excess <= options_.target_volume_error * mesh_volume)
        break;
      if (worst < 0) break;
      const Piece parent = pieces[worst];
      std::optional<std::pair<Piece, Piece>> best;
      double best_excess = 0;
      for (const auto& [axis, at] : candidates(parent.cell)) {
        auto [ca, cb] = split(parent.cell, axis, at);
        Piece pa = make_piece(ca), pb = make_piece(cb);
        const double e = (pa.hull ? pa.excess() : 0) + (pb.hull ? pb.excess() : 0);
        if (!best || e < best_excess - 1e-6 * mesh_volume) {
          best_excess = e;
          best = std::pair{std::move(pa), std::move(pb)};
        }
      }
      if (!best) {
        final_piece[worst] = true;  // too small to cut further
        continue;
      }
      best->first.deviation = deviation_of(best->first);
      best->second.deviation = deviation_of(best->second);
      pieces[worst] = std::move(best->first);
      final_piece[worst] = false;
      pieces.push_back(std::move(best->second));
      final_piece.push_back(false);
    }
    std::vector<TriangleMesh> parts;
    for (auto& piece : pieces)
      if (piece.hull) parts.push_back(std::move(*piece.hull));
    return parts;
  }

 private:
  const TriangleMesh& mesh_;
  DecompositionOptions options_;
  AxisRays rays_;
  Scanlines scan_;
  SurfaceDistance surface_;
  Cell root_{};
  std::uint64_t deviation_stream_ = 0;
};

}  // namespace

std::vector<TriangleMesh> decompose_convex(const TriangleMesh& mesh,
                                           const DecompositionOptions& options,
                                           DecompositionReport* report) {
  if (options.resolution < 4 || options.max_parts < 1 || !(options.target_volume_error >= 0) ||
      !(options.target_surface_deviation_m > 0) || options.deviation_samples_per_part < 1)
    fail("decompose_convex",
         "resolution >= 4, max_parts >= 1, target_volume_error >= 0, "
         "target_surface_deviation_m > 0, deviation_samples_per_part >= 1 needed");
  const double volume = mass_properties(mesh, 1.0).volume_m3;
  if (!(volume > 0)) fail("decompose_convex", "the mesh encloses no volume");
  Decomposer decomposer(mesh, options);
  std::vector<TriangleMesh> parts = decomposer.run(volume);
  if (report) {
    report->method = "decomposed";
    report->mesh_count = 1;
    report->part_count = parts.size();
    report->triangle_count = mesh.triangles.size();
    report->mesh_volume_m3 = volume;
    report->parts_volume_m3 = 0;
    for (const auto& p : parts) report->parts_volume_m3 += mass_properties(p, 1.0).volume_m3;
    report->volume_error = (report->parts_volume_m3 - volume) / volume;
    const SurfaceDeviation deviation =
        surface_deviation(parts, mesh, MeshImportOptions{}.deviation_samples, 0);
    report->max_surface_deviation_m = deviation.max_m;
    report->deviation_samples = deviation.samples;
  }
  return parts;
}

namespace {

// Outward planes (n, d: n.p <= d inside) of a convex part, one per face.
std::vector<std::pair<Vec3, double>> outward_planes(const TriangleMesh& part) {
  std::vector<std::pair<Vec3, double>> planes;
  for (std::size_t t = 0; t < part.triangles.size(); ++t) {
    const Vec3 n = triangle_normal(part, int(t));
    planes.push_back({n, n.dot(part.vertices[part.triangles[t][0]])});
  }
  return planes;
}

// How far p is outside the part of these planes (< 0 inside).
double outside_of(const std::vector<std::pair<Vec3, double>>& planes, const Vec3& p) {
  double outside = -std::numeric_limits<double>::infinity();
  for (const auto& [n, d] : planes) outside = std::max(outside, n.dot(p) - d);
  return outside;
}

// A point of a face two parts share lies on or in the other part: within this of its planes
// (the parts' vertices are rounded to float, ~1e-7 relative).
constexpr double kSharedToleranceM = 1e-6;

// `samples` area-weighted points of the parts' surfaces (Rng(seed)), those on faces two parts
// share dropped: points of the union's outer surface.
std::vector<Vec3> outer_surface_samples(
    std::span<const TriangleMesh> parts,
    const std::vector<std::vector<std::pair<Vec3, double>>>& planes, std::size_t samples,
    std::uint64_t seed) {
  TriangleMesh all;
  std::vector<std::size_t> part_of;  // per triangle of `all`
  for (std::size_t i = 0; i < parts.size(); ++i) {
    all.append(parts[i]);
    part_of.insert(part_of.end(), parts[i].triangles.size(), i);
  }
  Rng rng(seed, {0x5d});
  std::vector<Vec3> out;
  for (const SurfaceSample& s : sample_surface(all, samples, rng)) {
    const std::size_t part = part_of[std::size_t(s.triangle)];
    bool shared = false;
    for (std::size_t j = 0; j < parts.size() && !shared; ++j)
      shared = j != part && outside_of(planes[j], s.point) < kSharedToleranceM;
    if (!shared) out.push_back(s.point);
  }
  return out;
}

std::vector<std::vector<std::pair<Vec3, double>>> parts_planes(
    std::span<const TriangleMesh> parts) {
  std::vector<std::vector<std::pair<Vec3, double>>> planes;
  for (const auto& part : parts) planes.push_back(outward_planes(part));
  return planes;
}

}  // namespace

SurfaceDeviation surface_deviation(std::span<const TriangleMesh> parts, const TriangleMesh& source,
                                   std::size_t samples, std::uint64_t seed) {
  const SurfaceDistance distance(source);
  SurfaceDeviation out;
  double sum = 0;
  for (const Vec3& p : outer_surface_samples(parts, parts_planes(parts), samples, seed)) {
    const double d = distance.distance(p);
    out.max_m = std::max(out.max_m, d);
    sum += d;
    ++out.samples;
  }
  if (out.samples > 0) out.mean_m = sum / double(out.samples);
  return out;
}

double convex_width(const TriangleMesh& hull) {
  double width = std::numeric_limits<double>::infinity();
  for (const auto& [n, d] : outward_planes(hull)) {
    double low = std::numeric_limits<double>::infinity();
    for (const Vec3& v : hull.vertices) low = std::min(low, n.dot(v));
    width = std::min(width, d - low);
  }
  return std::isfinite(width) ? width : 0.0;
}

DecompositionCheck check_decomposition(std::span<const TriangleMesh> parts,
                                       const TriangleMesh& source, std::size_t samples,
                                       std::uint64_t seed) {
  if (parts.empty() || source.empty())
    fail("check_decomposition", "{} parts and {} source triangles: both needed", parts.size(),
         source.triangles.size());
  DecompositionCheck out;
  out.thinnest_part_m = std::numeric_limits<double>::infinity();
  for (const auto& part : parts) {
    const double width = convex_width(part);
    out.thinnest_part_m = std::min(out.thinnest_part_m, width);
    out.thin_parts += width < kThinnestHeldWallM;
  }
  const auto planes = parts_planes(parts);
  const std::vector<Vec3> outer = outer_surface_samples(parts, planes, samples, seed);
  TriangleMesh all;
  for (const auto& part : parts) all.append(part);
  const SurfaceDistance to_parts(all);
  std::optional<PointSetDistance> to_outer;
  if (!outer.empty()) to_outer.emplace(outer);
  Rng rng(seed, {0x5e});
  double sum = 0;
  for (const SurfaceSample& s : sample_surface(source, samples, rng)) {
    bool inside = false;
    for (std::size_t j = 0; j < parts.size() && !inside; ++j)
      inside = outside_of(planes[j], s.point) < -kSharedToleranceM;
    // The nearest point of any part's faces is the nearest of the union's boundary unless it
    // lies on a face two parts share (then it is inside the union: only the samples tell).
    const Vec3 q = to_parts.closest_point(s.point);
    std::size_t touching = 0;
    for (std::size_t j = 0; j < parts.size() && inside && touching < 2; ++j)
      touching += outside_of(planes[j], q) < kSharedToleranceM;
    const double d = touching >= 2 && to_outer ? to_outer->distance(s.point) : (q - s.point).norm();
    out.mesh_to_parts_max_m = std::max(out.mesh_to_parts_max_m, d);
    sum += d;
    ++out.samples;
  }
  if (out.samples > 0) out.mesh_to_parts_mean_m = sum / double(out.samples);
  return out;
}

// --- import -----------------------------------------------------------------------------------

namespace {

struct EdgeDefects {
  std::size_t boundary = 0;      // edges of one triangle
  std::size_t holes = 0;         // loops (connected sets) of boundary edges
  std::size_t non_manifold = 0;  // edges of three or more triangles
  std::size_t misoriented = 0;   // two triangles, both using the edge in the same direction
};

EdgeDefects edge_defects(const TriangleMesh& mesh) {
  std::map<std::pair<int, int>, std::array<int, 2>> uses;  // (lo, hi) -> uses lo->hi, hi->lo
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      ++uses[{std::min(a, b), std::max(a, b)}][a < b ? 0 : 1];
    }
  EdgeDefects d;
  std::vector<int> parent(mesh.vertices.size());
  for (std::size_t i = 0; i < parent.size(); ++i) parent[i] = int(i);
  auto root = [&](int v) {
    while (parent[std::size_t(v)] != v)
      v = parent[std::size_t(v)] = parent[std::size_t(parent[std::size_t(v)])];
    return v;
  };
  std::set<int> boundary_vertices;
  for (const auto& [edge, n] : uses) {
    const int total = n[0] + n[1];
    if (total == 1) {
      ++d.boundary;
      parent[std::size_t(root(edge.first))] = root(edge.second);
      boundary_vertices.insert(edge.first);
      boundary_vertices.insert(edge.second);
    } else if (total > 2) {
      ++d.non_manifold;
    } else if (n[0] != 1) {
      ++d.misoriented;
    }
  }
  std::set<int> loops;
  for (int v : boundary_vertices) loops.insert(root(v));
  d.holes = loops.size();
  return d;
}

bool is_closed_convex(const TriangleMesh& mesh, double convex_tolerance) {
  if (mesh.vertices.size() < 4 || mesh.open_edge_count() > 0) return false;
  const double volume = std::abs(mass_properties(mesh, 1.0).volume_m3);
  if (!(volume > 0)) return false;
  try {
    return mass_properties(convex_hull(mesh.vertices), 1.0).volume_m3 <=
           (1 + convex_tolerance) * volume;
  } catch (const Error&) {
    return false;
  }
}

// The meshes as one, vertices at the same position merged (they were rounded alike).
TriangleMesh welded(const std::vector<NamedMesh>& meshes) {
  TriangleMesh out;
  std::map<std::array<double, 3>, int> index;
  for (const auto& m : meshes) {
    std::vector<int> remap;
    for (const Vec3& v : m.mesh.vertices) {
      auto [it, inserted] =
          index.emplace(std::array{v.x(), v.y(), v.z()}, static_cast<int>(out.vertices.size()));
      if (inserted) out.vertices.push_back(v);
      remap.push_back(it->second);
    }
    for (const auto& t : m.mesh.triangles)
      out.triangles.emplace_back(remap[t[0]], remap[t[1]], remap[t[2]]);
  }
  return out;
}

// A hull of at most `max_vertices` of the hull's own vertices, inscribed in it: greedily, the
// vertex farthest outside the hull of those chosen so far (starting from the extremes along the
// axes), as V-HACD caps its hulls. Collision cost grows with a hull's vertices and edges.
TriangleMesh simplified_hull(const TriangleMesh& hull, std::size_t max_vertices) {
  if (hull.vertices.size() <= max_vertices) return hull;
  const std::vector<Vec3>& v = hull.vertices;
  std::vector<std::size_t> chosen;
  for (int axis = 0; axis < 3; ++axis)
    for (int sign : {-1, 1}) {
      std::size_t best = 0;
      for (std::size_t i = 1; i < v.size(); ++i)
        if (sign * v[i][axis] > sign * v[best][axis]) best = i;
      if (std::find(chosen.begin(), chosen.end(), best) == chosen.end()) chosen.push_back(best);
    }
  // Fewer than four distinct extremes (or coplanar ones): the farthest points from them.
  while (chosen.size() < 4) {
    std::size_t best = 0;
    double best_d = -1;
    for (std::size_t i = 0; i < v.size(); ++i) {
      double d = std::numeric_limits<double>::infinity();
      for (std::size_t c : chosen) d = std::min(d, (v[i] - v[c]).norm());
      if (d > best_d) best_d = d, best = i;
    }
    chosen.push_back(best);
  }
  TriangleMesh current;
  for (;;) {
    std::vector<Vec3> points;
    for (std::size_t c : chosen) points.push_back(v[c]);
    try {
      current = convex_hull(points);
    } catch (const Error&) {  // still flat: add the next farthest point by distance
      current = {};
    }
    if (chosen.size() >= max_vertices) break;
    std::size_t best = 0;
    double best_d = 0;
    for (std::size_t i = 0; i < v.size(); ++i) {
      double d = current.triangles.empty() ? std::numeric_limits<double>::infinity() : -1e300;
      for (std::size_t t = 0; t < current.triangles.size(); ++t)
        d = std::max(d, triangle_normal(current, static_cast<int>(t))
                            .dot(v[i] - current.vertices[current.triangles[t][0]]));
      if (current.triangles.empty())
        for (std::size_t c : chosen) d = std::min(d, (v[i] - v[c]).norm());
      if (d > best_d) best_d = d, best = i;
    }
    if (best_d <= 0) break;  // every vertex inside: the hull is exact already
    chosen.push_back(best);
  }
  return current.triangles.empty() ? hull : current;
}

// The file within max_file_mb, read and scaled (read_mesh_file's checks).
std::vector<NamedMesh> read_within_file_limit(const std::filesystem::path& file,
                                              const MeshImportOptions& options) {
  std::error_code ec;
  if (const auto bytes = std::filesystem::file_size(file, ec);
      !ec && static_cast<double>(bytes) > options.max_file_mb * (1 << 20))
    refuse(MeshFailure::kTooLarge, file.string(), "file is {:.1f} MiB, over the limit of {} MiB",
           static_cast<double>(bytes) / (1 << 20), options.max_file_mb);
  return read_mesh_file(file, options.scale);
}

struct MeshExtent {
  Eigen::AlignedBox3d bounds;
  std::size_t triangles = 0;
};

MeshExtent extent_of(const std::vector<NamedMesh>& meshes) {
  MeshExtent extent;
  for (const auto& m : meshes) {
    extent.bounds.extend(m.mesh.bounds());
    extent.triangles += m.mesh.triangles.size();
  }
  return extent;
}

void check_triangle_limit(const std::string& where, std::size_t triangles,
                          const MeshImportOptions& options) {
  if (triangles > options.max_triangles)
    refuse(MeshFailure::kTooManyTriangles, where, "{} triangles, over the limit of {}", triangles,
           options.max_triangles);
}

// Several meshes are a convex decomposition (V-HACD's output, our own object files) when each
// is a closed convex solid; otherwise (ShapeNet's OBJ groups by material, a scan in pieces)
// they are pieces of one surface, welded into one mesh.
bool is_given_decomposition(const std::vector<NamedMesh>& meshes,
                            const MeshImportOptions& options) {
  return meshes.size() > 1 && std::all_of(meshes.begin(), meshes.end(), [&](const NamedMesh& m) {
           return is_closed_convex(m.mesh, options.convex_tolerance);
         });
}

void check_part_limit(const std::string& where, std::size_t parts,
                      const MeshImportOptions& options) {
  if (parts > static_cast<std::size_t>(options.decomposition.max_parts))
    refuse(MeshFailure::kTooManyParts, where,
           "{} meshes (each a closed convex part), over the limit of {} parts", parts,
           options.decomposition.max_parts);
}

// The largest extent after scaling within [min_size_m, max_size_m].
void check_size(const std::string& where, const Eigen::AlignedBox3d& bounds,
                const MeshImportOptions& options) {
  const double size = bounds.sizes().maxCoeff();
  if (size > options.max_size_m)
    refuse(
        MeshFailure::kTooLarge, where,
        "object is {:.4g} m across after scaling by {}: larger than {} m (wrong scale or units?)",
        size, options.scale, options.max_size_m);
  if (size < options.min_size_m)
    refuse(
        MeshFailure::kTooSmall, where,
        "object is {:.4g} m across after scaling by {}: smaller than {} m (wrong scale or units?)",
        size, options.scale, options.min_size_m);
}

// The object named after the file, with no parts yet, and the report's counts.
ImportedObject new_import(const std::filesystem::path& file, std::size_t mesh_count,
                          std::size_t triangles, const MeshImportOptions& options) {
  ImportedObject result;
  ObjectModel& object = result.object;
  object.name = file.stem().string();
  object.category = "mesh";
  object.source = file.string();
  object.scale = options.scale;
  object.density_kg_m3 = options.density_kg_m3;
  object.friction = options.friction;
  result.report.mesh_count = mesh_count;
  result.report.triangle_count = triangles;
  return result;
}

// Adds the (simplified) hull of `points`, rounded to file precision; false if it has no volume.
bool add_part(ObjectModel& object, const std::string& name, const std::vector<Vec3>& points,
              const MeshImportOptions& options) {
  std::vector<Vec3> rounded;
  for (const Vec3& p : points) rounded.push_back(round_to_file_precision(p));
  try {
    object.parts.push_back(
        {name, "body", simplified_hull(convex_hull(rounded), options.max_hull_vertices)});
  } catch (const Error&) {
    return false;
  }
  return true;
}

// The parts against the surface they stand for: the report and the object's JSON keep it.
// Reads report.method and report.volume_error, so it comes last.
void measure_deviation(ImportedObject& result, const TriangleMesh& source,
                       const MeshImportOptions& options) {
  ObjectModel& object = result.object;
  DecompositionReport& report = result.report;
  std::vector<TriangleMesh> hulls;
  for (const auto& p : object.parts) hulls.push_back(p.hull);
  const SurfaceDeviation deviation = surface_deviation(hulls, source, options.deviation_samples, 0);
  report.max_surface_deviation_m = deviation.max_m;
  report.deviation_samples = deviation.samples;
  const DecompositionCheck check = check_decomposition(hulls, source, options.deviation_samples);
  report.has_grasp_check = true;
  report.mesh_to_parts_max_m = check.mesh_to_parts_max_m;
  report.mesh_to_parts_mean_m = check.mesh_to_parts_mean_m;
  report.thinnest_part_m = check.thinnest_part_m;
  report.thin_parts = check.thin_parts;
  object.approximation = MeshApproximation{
      report.method,
      report.method == "given" ? std::numeric_limits<double>::quiet_NaN() : report.volume_error,
      deviation.max_m, deviation.samples};
}

// A decomposition given in the file: one part per mesh, mass properties from the parts.
void import_given_parts(const std::string& where, const std::vector<NamedMesh>& meshes,
                        const MeshImportOptions& options, ImportedObject& result) {
  ObjectModel& object = result.object;
  TriangleMesh given;  // the file's meshes, each standing for its hull
  for (const auto& m : meshes) {
    // A part that is a hull already is kept as the file has it (our own object files read
    // back exactly as `graspflow objects` wrote them; re-hulling would reorder its faces).
    if (m.mesh.vertices.size() <= options.max_hull_vertices &&
        convex_part_problem(m.mesh).empty()) {
      object.parts.push_back({m.name, "body", m.mesh});
      given.append(m.mesh);
      continue;
    }
    if (!add_part(object, m.name, m.mesh.vertices, options))
      refuse(MeshFailure::kDegenerate, where, "mesh '{}' is flat or degenerate (zero volume)",
             m.name);
    given.append(m.mesh);
  }
  object.update_mass();
  result.report.method = "given";
  result.report.parts_volume_m3 = object.mass.volume_m3;
  result.report.part_count = object.parts.size();
  measure_deviation(result, given, options);
}

// Not watertight: say how, so the user knows what to repair.
[[noreturn]] void refuse_not_watertight(const std::string& where, const TriangleMesh& mesh,
                                        const std::string& name, const MeshRepairReport& repair) {
  const EdgeDefects d = edge_defects(mesh);
  std::vector<std::string> what;
  if (d.boundary > 0)
    what.push_back(fmt::format("{} hole(s) ({} edges with one triangle)", d.holes, d.boundary));
  if (d.non_manifold > 0)
    what.push_back(fmt::format("{} edges shared by more than two triangles", d.non_manifold));
  if (d.misoriented > 0)
    what.push_back(
        fmt::format("{} edges between triangles of opposite orientation", d.misoriented));
  refuse(MeshFailure::kNotClosed, where,
         "mesh '{}' is not watertight: {}{}; a closed, consistently oriented surface is needed "
         "for its volume and decomposition (import it with --repair wrap, close it in a mesh "
         "editor, or give its convex parts as separate meshes)",
         name, fmt::join(what, ", "),
         repair.attempted ? fmt::format(" (repair: {})", repair.summary()) : "");
}

// The file's meshes as one closed surface: welded, then closed (repair: close, where needed) or
// wrapped (repair: wrap, always); one still open is refused. `given` keeps the welded input.
TriangleMesh closed_mesh(const std::string& where, const std::vector<NamedMesh>& meshes,
                         const MeshImportOptions& options, ImportedObject& result,
                         TriangleMesh& given) {
  given = meshes.size() == 1 ? meshes[0].mesh : welded(meshes);
  TriangleMesh mesh = given;
  if (options.repair == RepairMode::kWrap) {
    try {
      result.wrap = wrap_mesh(mesh, options.wrap_options, options.deviation_samples);
    } catch (const MeshImportError&) {
      throw;
    } catch (const Error& e) {
      refuse(MeshFailure::kNotClosed, where, "mesh '{}': {}", meshes[0].name, e.what());
    }
    return mesh;
  }
  if (mesh.open_edge_count() > 0 && options.repair == RepairMode::kClose)
    result.repair = repair_mesh(mesh, options.repair_options);
  if (mesh.open_edge_count() > 0) refuse_not_watertight(where, mesh, meshes[0].name, result.repair);
  return mesh;
}

// The closed mesh's mass properties, refusing zero volume; an inside-out mesh is flipped.
MassProperties outward_mass(const std::string& where, TriangleMesh& mesh,
                            const Eigen::AlignedBox3d& bounds, double density_kg_m3) {
  MassProperties props = mass_properties(mesh, density_kg_m3);
  const double box_volume = bounds.sizes().prod();
  if (!(std::abs(props.volume_m3) > 1e-9 * std::max(box_volume, 1e-30)))
    refuse(MeshFailure::kDegenerate, where, "mesh encloses zero volume ({:.3g} m^3)",
           props.volume_m3);
  if (props.volume_m3 < 0) {  // inside-out: flip every triangle
    for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
    props = mass_properties(mesh, density_kg_m3);
  }
  return props;
}

// The closed mesh's parts: its hull if it is convex within convex_tolerance, else decomposed.
void split_into_parts(const std::string& where, const TriangleMesh& mesh, double volume_m3,
                      const MeshImportOptions& options, ImportedObject& result) {
  ObjectModel& object = result.object;
  const TriangleMesh hull = convex_hull(mesh.vertices);
  const double hull_volume = mass_properties(hull, 1.0).volume_m3;
  if (hull_volume <= (1 + options.convex_tolerance) * volume_m3) {
    add_part(object, "body_0", hull.vertices, options);
    result.report.method = "convex";
  } else {
    const auto parts = decompose_convex(mesh, options.decomposition);
    for (std::size_t i = 0; i < parts.size(); ++i)
      add_part(object, fmt::format("body_{}", object.parts.size()), parts[i].vertices, options);
    result.report.method = "decomposed";
  }
  if (object.parts.empty())
    refuse(MeshFailure::kDegenerate, where, "decomposition produced no parts");
}

// The mesh's own mass properties on the object, and the parts' volumes against the mesh's.
void report_parts_volume(const MassProperties& props, ImportedObject& result) {
  ObjectModel& object = result.object;
  DecompositionReport& report = result.report;
  object.mass = props;  // exact, from the mesh itself
  object.mass_from_mesh = true;
  report.part_count = object.parts.size();
  for (const auto& p : object.parts)
    report.parts_volume_m3 += mass_properties(p.hull, 1.0).volume_m3;
  report.volume_error = (report.parts_volume_m3 - report.mesh_volume_m3) / report.mesh_volume_m3;
}

}  // namespace

ImportedObject import_mesh(const std::filesystem::path& file, const MeshImportOptions& options) {
  const std::string where = file.string();
  const std::vector<NamedMesh> meshes = read_within_file_limit(file, options);
  const MeshExtent extent = extent_of(meshes);
  check_triangle_limit(where, extent.triangles, options);
  const bool given_parts = is_given_decomposition(meshes, options);
  if (given_parts) check_part_limit(where, meshes.size(), options);
  check_size(where, extent.bounds, options);

  ImportedObject result = new_import(file, meshes.size(), extent.triangles, options);
  if (given_parts) {
    import_given_parts(where, meshes, options, result);
    return result;
  }
  TriangleMesh given;
  TriangleMesh mesh = closed_mesh(where, meshes, options, result, given);
  const MassProperties props = outward_mass(where, mesh, extent.bounds, options.density_kg_m3);
  result.report.mesh_volume_m3 = props.volume_m3;
  split_into_parts(where, mesh, props.volume_m3, options, result);
  report_parts_volume(props, result);
  // Against the surface the file gave, not the closed one: a filled hole or a wrap's offset is
  // part of what the parts deviate by (an open cone closed into a solid shows its base).
  measure_deviation(result, given, options);
  return result;
}

}  // namespace graspflow::objects
