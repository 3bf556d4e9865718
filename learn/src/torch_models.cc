// The TorchScript models: their definitions (TorchScript source compiled in C++, so the saved
// files are ordinary TorchScript archives), loading and checking, and inference with pose
// gradients.
#include <fmt/format.h>
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/error.h"
#include "graspflow/learn/models.h"
#include "graspflow/objects/grasp_frame.h"
#include "torch_support.h"

namespace graspflow::learn {

namespace {
// LibTorch allocates and frees tens of megabytes per operation. Above glibc's mmap threshold
// every such buffer is a fresh mapping, and page faults then cost more than the arithmetic (a
// 10x slowdown measured here); chunks below 32 MB on a heap that is not trimmed are reused.
void keep_large_buffers() {
  static const bool done = [] {
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_TRIM_THRESHOLD, 512 << 20);
    return true;
  }();
  (void)done;
}
}  // namespace

void set_torch_threads(int threads) {
  keep_large_buffers();
  if (threads > 0) at::set_num_threads(threads);
}

double matmul_gflops(int repeats) {
  torch::NoGradGuard no_grad;
  const torch::Tensor a = torch::ones({1024, 1024}), b = torch::ones({1024, 1024});
  std::vector<double> rates;
  for (int i = 0; i < std::max(repeats, 1); ++i) {
    const auto start = std::chrono::steady_clock::now();
    const torch::Tensor c = torch::matmul(a, b);
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    rates.push_back(2.0 * 1024 * 1024 * 1024 / s / 1e9);
  }
  std::sort(rates.begin(), rates.end());
  return rates[rates.size() / 2];
}

torch::Tensor poses_tensor(std::span<const Pose> X, torch::Dtype dtype) {
  torch::Tensor t = torch::empty({static_cast<std::int64_t>(X.size()), 4, 4}, torch::kFloat64);
  double* p = t.data_ptr<double>();
  for (std::size_t i = 0; i < X.size(); ++i)
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) p[i * 16 + r * 4 + c] = X[i].matrix()(r, c);
  return t.to(dtype);
}

std::vector<Pose> tensor_poses(const torch::Tensor& X) {
  const torch::Tensor t = X.detach().to(torch::kFloat64).contiguous();
  const double* p = t.data_ptr<double>();
  std::vector<Pose> poses(static_cast<std::size_t>(t.size(0)));
  for (std::size_t i = 0; i < poses.size(); ++i) {
    Pose& pose = poses[i];
    pose.setIdentity();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) pose.matrix()(r, c) = p[i * 16 + r * 4 + c];
  }
  return poses;
}

torch::Tensor cloud_tensor(std::span<const Vec3> cloud, int expected_points,
                           const std::string& where, torch::Dtype dtype) {
  if (expected_points > 0 && cloud.size() != static_cast<std::size_t>(expected_points))
    fail(where, "the cloud has {} points, the model takes {}", cloud.size(), expected_points);
  torch::Tensor t = torch::empty({static_cast<std::int64_t>(cloud.size()), 3}, torch::kFloat64);
  double* p = t.data_ptr<double>();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!cloud[i].allFinite()) fail(where, "cloud point {} is not finite", i);
    for (int k = 0; k < 3; ++k) p[i * 3 + k] = cloud[i][k];
  }
  return t.to(dtype);
}

namespace {

// Registers an MLP's weights ("{prefix}{i}_w" (in,out), "{prefix}{i}_b") and returns the
// TorchScript lines applying it to variable `var` (ReLU after every layer but the last if
// `last_linear`). `field` is the config's list of the widths, for errors ("stability.head_layers").
std::string mlp(torch::jit::Module& m, Rng& rng, const std::string& field,
                const std::string& prefix, const std::string& var, int in,
                const std::vector<int>& widths, bool last_linear) {
  std::string code;
  for (std::size_t i = 0; i < widths.size(); ++i) {
    const int out = widths[i];
    if (out <= 0) fail(field, "layer {} has width {}; widths must be positive", i + 1, out);
    const double bound = 1.0 / std::sqrt(static_cast<double>(in));
    torch::Tensor w = torch::empty({in, out}, torch::kFloat64);
    torch::Tensor b = torch::empty({out}, torch::kFloat64);
    for (std::int64_t k = 0; k < w.numel(); ++k)
      w.data_ptr<double>()[k] = rng.uniform(-bound, bound);
    for (std::int64_t k = 0; k < b.numel(); ++k)
      b.data_ptr<double>()[k] = rng.uniform(-bound, bound);
    const std::string name = fmt::format("{}{}", prefix, i);
    m.register_parameter(name + "_w", w.to(torch::kFloat32).requires_grad_(true), false);
    m.register_parameter(name + "_b", b.to(torch::kFloat32).requires_grad_(true), false);
    const bool relu = !(last_linear && i + 1 == widths.size());
    code += fmt::format("        {v} = {o}torch.matmul({v}, self.{n}_w) + self.{n}_b{c}\n",
                        fmt::arg("v", var), fmt::arg("n", name),
                        fmt::arg("o", relu ? "torch.relu(" : ""), fmt::arg("c", relu ? ")" : ""));
    in = out;
  }
  return code;
}

// TorchScript methods written indented by 4 (to read well here) compiled at column 0.
void define(torch::jit::Module& m, const std::string& source) {
  std::string out;
  std::istringstream lines(source);
  for (std::string line; std::getline(lines, line);)
    out += (line.rfind("    ", 0) == 0 ? line.substr(4) : line) + "\n";
  m.define(out);
}

void common_attributes(torch::jit::Module& m, const char* kind, int num_points) {
  m.register_attribute("kind", c10::StringType::get(), std::string(kind));
  m.register_attribute("contract_version", c10::IntType::get(), kContractVersion);
  m.register_attribute("num_points", c10::IntType::get(), static_cast<std::int64_t>(num_points));
  m.register_attribute("provenance", c10::StringType::get(), std::string());
}

}  // namespace

torch::jit::Module build_stability_module(const StabilityTrainConfig& config, int num_points,
                                          Rng& rng) {
  if (config.neighbours > num_points)
    fail("stability.neighbours", "{} exceeds the cloud's {} points", config.neighbours, num_points);
  if (config.point_layers.empty()) fail("stability.point_layers", "needs at least one layer");
  if (config.head_layers.empty()) fail("stability.head_layers", "needs at least one layer");
  torch::jit::Module m("GraspflowStability");
  common_attributes(m, kStabilityKind, num_points);
  m.register_attribute("neighbours", c10::IntType::get(),
                       static_cast<std::int64_t>(config.neighbours));
  m.register_attribute("scale", c10::FloatType::get(), config.coordinate_scale_m);
  // Neighbours by an ellipsoidal distance covering the whole hand (palm 0.2 m wide, fingers to
  // z = 0.112 m), so the model sees what the palm and fingers would hit, not only the closing
  // region.
  m.register_buffer("centre", torch::tensor({0.0, 0.0, 0.06}, torch::kFloat32));
  m.register_buffer("axes", torch::tensor({0.11, 0.035, 0.07}, torch::kFloat32));
  const std::string point_mlp =
      mlp(m, rng, "stability.point_layers", "p", "h", 3, config.point_layers, false);
  const std::string head_mlp = mlp(m, rng, "stability.head_layers", "h", "x",
                                   config.point_layers.back() + 3, config.head_layers, false);
  const int last = config.head_layers.back();
  const std::string out_mlp = mlp(m, rng, "", "out", "logit", last, {1}, true);
  const std::string aux_mlp = mlp(m, rng, "", "aux", "aux", last, {6}, true);
  define(m, R"(
    def score(self, points: Tensor, grasps: Tensor) -> Tuple[Tensor, Tensor]:
        # points (B,P,3) in O, grasps (B,4,4) X_OG: everything below is in the grasp frame.
        # The neighbours are chosen on detached poses (the choice has no gradient), and only
        # they and the centroid are moved into G with gradient: autograd then tracks B x K
        # points, not B x P (measured 0.25 -> 0.18 s for 1000 grasps with gradients).
        R = grasps[:, :3, :3]
        t = grasps[:, :3, 3]
        all_local = torch.matmul(points - t.detach().unsqueeze(1), R.detach())
        dist = (((all_local - self.centre) / self.axes) ** 2).sum(-1)
        index = torch.topk(dist, self.neighbours, dim=1, largest=False).indices
        near = torch.gather(points, 1, index.unsqueeze(-1).expand(-1, -1, 3))
        h = torch.matmul(near - t.unsqueeze(1), R) / self.scale
        centroid = torch.matmul((points.mean(dim=1) - t).unsqueeze(1), R).squeeze(1)
)" + point_mlp + R"(
        x = torch.cat([h.amax(dim=1), centroid / self.scale], dim=1)
)" + head_mlp + R"(
        logit = x
)" + out_mlp + R"(
        aux = x
)" + aux_mlp + R"(
        return logit.squeeze(-1), aux

    def forward(self, points: Tensor, grasps: Tensor) -> Tensor:
        b = grasps.size(0)
        return self.score(points.unsqueeze(0).expand(b, -1, -1), grasps)[0]
)");
  return m;
}

namespace {
// The decoder's tail: x[:, :4] a quaternion, x[:, 4:] the translation in scale units relative to
// `origin` (B,3); returns (B,4,4) X_OG.
constexpr const char* kDecodePose = R"(
    def pose_from(self, x: Tensor, origin: Tensor) -> Tensor:
        b = x.size(0)
        q = x[:, :4]
        q = q / (q * q).sum(dim=1, keepdim=True).sqrt().clamp_min(1e-8)
        t = x[:, 4:] * self.scale + origin
        w, i, j, k = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
        R = torch.stack([1 - 2 * (j * j + k * k), 2 * (i * j - w * k), 2 * (i * k + w * j),
                         2 * (i * j + w * k), 1 - 2 * (i * i + k * k), 2 * (j * k - w * i),
                         2 * (i * k - w * j), 2 * (j * k + w * i), 1 - 2 * (i * i + j * j)],
                        dim=1).reshape(b, 3, 3)
        top = torch.cat([R, t.unsqueeze(2)], dim=2)
        bottom = torch.zeros(b, 1, 4, dtype=top.dtype)
        bottom[:, 0, 3] = 1.0
        return torch.cat([top, bottom], dim=1)
)";
}  // namespace

torch::jit::Module build_vae_module(const VaeTrainConfig& config, int num_points, Rng& rng) {
  if (config.cloud_layers.empty()) fail("vae.cloud_layers", "needs at least one layer");
  if (config.mlp_layers.empty()) fail("vae.mlp_layers", "needs at least one layer");
  const bool anchored = config.conditioning == "anchor";
  if (anchored && config.anchor_layers.empty())
    fail("vae.anchor_layers", "needs at least one layer with conditioning: anchor");
  torch::jit::Module m("GraspflowVae");
  common_attributes(m, kVaeKind, num_points);
  // An anchored model's last latent picks the anchor (train.h).
  m.register_attribute("latent_size", c10::IntType::get(),
                       static_cast<std::int64_t>(config.latent_size + (anchored ? 1 : 0)));
  m.register_attribute("scale", c10::FloatType::get(), config.coordinate_scale_m);
  m.register_attribute("conditioning", c10::StringType::get(), config.conditioning);
  const int code = config.cloud_layers.back();
  const int latent = config.latent_size;
  const int position = anchored ? 3 : 0;  // the anchor's position joins code and grasp
  std::vector<int> encoder = config.mlp_layers, decoder = config.mlp_layers;
  encoder.push_back(2 * latent);
  decoder.push_back(7);
  const std::string cloud_mlp =
      mlp(m, rng, "vae.cloud_layers", "c", "h", 3, config.cloud_layers, false);
  const std::string encoder_mlp =
      mlp(m, rng, "vae.mlp_layers", "e", "x", code + position + 9, encoder, true);
  const std::string decoder_mlp =
      mlp(m, rng, "vae.mlp_layers", "d", "x", code + position + latent, decoder, true);
  if (!anchored) {
    define(m, R"(
    def cloud_code(self, points: Tensor) -> Tuple[Tensor, Tensor]:
        mean = points.mean(dim=0)
        h = (points - mean) / self.scale
)" + cloud_mlp + R"(
        return h.amax(dim=0), mean

    def encode_code(self, code: Tensor, mean: Tensor, grasps: Tensor) -> Tensor:
        b = grasps.size(0)
        t = (grasps[:, :3, 3] - mean) / self.scale
        r = grasps[:, :3, :2].reshape(b, 6)
        x = torch.cat([code.unsqueeze(0).expand(b, -1), t, r], dim=1)
)" + encoder_mlp + R"(
        return x

    def decode_code(self, code: Tensor, mean: Tensor, z: Tensor) -> Tensor:
        b = z.size(0)
        x = torch.cat([code.unsqueeze(0).expand(b, -1), z], dim=1)
)" + decoder_mlp + R"(
        return self.pose_from(x, mean.unsqueeze(0).expand(b, -1))
)" + kDecodePose + R"(
    def forward(self, points: Tensor, z: Tensor) -> Tensor:
        code, mean = self.cloud_code(points)
        return self.decode_code(code, mean, z)

    def encode(self, points: Tensor, grasps: Tensor) -> Tensor:
        code, mean = self.cloud_code(points)
        return self.encode_code(code, mean, grasps)
)");
    return m;
  }
  std::vector<int> anchor = config.anchor_layers;
  anchor.push_back(1);
  const std::string anchor_mlp = mlp(m, rng, "vae.anchor_layers", "a", "a",
                                     config.cloud_layers.back() + code + 3, anchor, true);
  m.register_attribute("tcp_z", c10::FloatType::get(), grasp_frame::kTcpZ);
  define(m, R"(
    def cloud_features(self, points: Tensor) -> Tuple[Tensor, Tensor, Tensor]:
        # The code, the mean and every point's anchor logit (P,).
        mean = points.mean(dim=0)
        p = (points - mean) / self.scale
        h = p
)" + cloud_mlp + R"(
        code = h.amax(dim=0)
        a = torch.cat([h, code.unsqueeze(0).expand(h.size(0), -1), p], dim=1)
)" + anchor_mlp +
                R"(
        return code, mean, a.squeeze(-1)

    def anchor_index(self, points: Tensor, grasps: Tensor) -> Tensor:
        # The cloud point nearest each grasp's pad centre (B,).
        tcp = grasps[:, :3, 3] + grasps[:, :3, 2] * self.tcp_z
        d = ((tcp.unsqueeze(1) - points.unsqueeze(0)) ** 2).sum(-1)
        return d.argmin(dim=1)

    def encode_at(self, code: Tensor, mean: Tensor, anchors: Tensor, grasps: Tensor) -> Tensor:
        b = grasps.size(0)
        t = (grasps[:, :3, 3] - anchors) / self.scale
        r = grasps[:, :3, :2].reshape(b, 6)
        x = torch.cat([code.unsqueeze(0).expand(b, -1), (anchors - mean) / self.scale, t, r], dim=1)
)" + encoder_mlp +
                R"(
        return x

    def decode_at(self, code: Tensor, mean: Tensor, anchors: Tensor, z: Tensor) -> Tensor:
        b = z.size(0)
        x = torch.cat([code.unsqueeze(0).expand(b, -1), (anchors - mean) / self.scale, z], dim=1)
)" + decoder_mlp +
                R"(
        return self.pose_from(x, anchors)
)" + kDecodePose +
                R"(
    def forward(self, points: Tensor, z: Tensor) -> Tensor:
        code, mean, logits = self.cloud_features(points)
        L = self.latent_size - 1
        # The last latent's normal quantile u picks the anchor by the inverse of the softmax's CDF.
        u = 0.5 * (1.0 + torch.erf(z[:, L] / 1.4142135623730951))
        cdf = torch.cumsum(torch.softmax(logits, dim=0), dim=0)
        index = torch.searchsorted(cdf, u.contiguous()).clamp(max=points.size(0) - 1)
        return self.decode_at(code, mean, points[index], z[:, :L])

    def quantile(self, u: Tensor) -> Tensor:
        return 1.4142135623730951 * torch.erfinv(2.0 * u.clamp(1e-6, 1.0 - 1e-6) - 1.0)

    def encode(self, points: Tensor, grasps: Tensor) -> Tensor:
        # Mean and log variance of z; the anchor's latent is the normal quantile of the middle of
        # its CDF interval, its spread half that interval's width in z.
        code, mean, logits = self.cloud_features(points)
        index = self.anchor_index(points, grasps)
        stats = self.encode_at(code, mean, points[index], grasps)
        L = self.latent_size - 1
        p = torch.softmax(logits, dim=0)
        hi = torch.cumsum(p, dim=0)[index]
        lo = hi - p[index]
        mid = self.quantile(0.5 * (lo + hi))
        spread = (0.5 * (self.quantile(hi) - self.quantile(lo))).clamp_min(1e-6)
        return torch.cat([stats[:, :L], mid.unsqueeze(1), stats[:, L:],
                          (2.0 * torch.log(spread)).unsqueeze(1)], dim=1)
)");
  return m;
}

torch::jit::Module load_module(const std::filesystem::path& path, const std::string& kind) {
  keep_large_buffers();
  if (!std::filesystem::is_regular_file(path)) fail(path.string(), "no such model file");
  torch::jit::Module m;
  try {
    m = torch::jit::load(path.string());
  } catch (const std::exception& e) {
    std::string what = e.what();
    what = what.substr(0, what.find('\n'));
    fail(path.string(), "not a readable TorchScript model ({})", what);
  }
  if (!m.hasattr("kind") || !m.attr("kind").isString())
    fail(path.string(), "TorchScript model without a 'kind' attribute: not a graspflow model");
  const std::string found = m.attr("kind").toStringRef();
  if (found != kind) fail(path.string(), "model kind is '{}', expected '{}'", found, kind);
  for (const char* name : {"contract_version", "num_points"})
    if (!m.hasattr(name) || !m.attr(name).isInt())
      fail(path.string(), "model without the integer attribute '{}'", name);
  if (m.attr("contract_version").toInt() != kContractVersion)
    fail(path.string(), "model contract_version {} is not the supported version {}",
         m.attr("contract_version").toInt(), kContractVersion);
  m.eval();
  for (torch::Tensor p : m.parameters()) p.requires_grad_(false);
  return m;
}

std::string module_bytes(torch::jit::Module& module) {
  std::ostringstream out;
  module.save(out);
  return std::move(out).str();
}

torch::Tensor control_points(torch::Dtype dtype) {
  torch::Tensor t = torch::empty({6, 3}, torch::kFloat64);
  for (int i = 0; i < 6; ++i)
    for (int k = 0; k < 3; ++k) t[i][k] = grasp_frame::kControlPoints[i][k];
  return t.to(dtype);
}

torch::Tensor control_point_l1(const torch::Tensor& predicted, const torch::Tensor& target) {
  const torch::Tensor c = control_points(predicted.scalar_type());
  const torch::Tensor mirror = torch::tensor({-1.0, -1.0, 1.0}, predicted.scalar_type());
  auto apply = [](const torch::Tensor& X, const torch::Tensor& points) {
    // (n,6,3): R c + t
    return torch::matmul(points, X.slice(1, 0, 3).slice(2, 0, 3).transpose(1, 2)) +
           X.slice(1, 0, 3).select(2, 3).unsqueeze(1);
  };
  const torch::Tensor p = apply(predicted, c);
  // GraspNet's: L1 over x, y, z, mean over the points.
  const torch::Tensor a = (p - apply(target, c)).abs().sum(2).mean(1);
  const torch::Tensor b = (p - apply(target, c * mirror)).abs().sum(2).mean(1);
  return torch::minimum(a, b);
}

// ---- StabilityModel ----

struct StabilityModel::Impl {
  std::filesystem::path path;
  mutable torch::jit::Module module;
  torch::Dtype dtype = torch::kFloat32;
  int num_points = 0;
  std::string provenance;
};

StabilityModel::StabilityModel(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
StabilityModel::StabilityModel(StabilityModel&&) noexcept = default;
StabilityModel& StabilityModel::operator=(StabilityModel&&) noexcept = default;
StabilityModel::~StabilityModel() = default;
int StabilityModel::num_points() const { return impl_->num_points; }
const std::string& StabilityModel::provenance() const { return impl_->provenance; }
const std::filesystem::path& StabilityModel::path() const { return impl_->path; }

namespace {
std::string provenance_of(const torch::jit::Module& m) {
  return m.hasattr("provenance") && m.attr("provenance").isString()
             ? m.attr("provenance").toStringRef()
             : std::string();
}
}  // namespace

StabilityModel StabilityModel::load(const std::filesystem::path& path, bool double_precision) {
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->module = load_module(path, kStabilityKind);
  if (double_precision) {
    impl->dtype = torch::kFloat64;
    impl->module.to(torch::kFloat64);
  }
  impl->num_points = static_cast<int>(impl->module.attr("num_points").toInt());
  impl->provenance = provenance_of(impl->module);
  return StabilityModel(std::move(impl));
}

void StabilityModel::save(const std::filesystem::path& path) const {
  write_file_atomically(path, module_bytes(impl_->module));
}

void StabilityModel::evaluate(std::span<const Vec3> cloud_O, std::span<const Pose> X_OG,
                              std::span<double> logit, std::span<refine::Tangent> gradient,
                              std::size_t batch) const {
  if (logit.size() != X_OG.size() || (!gradient.empty() && gradient.size() != X_OG.size()))
    fail("StabilityModel::evaluate", "{} grasps, {} logits, {} gradients", X_OG.size(),
         logit.size(), gradient.size());
  const std::string where = impl_->path.string();
  const torch::Tensor cloud = cloud_tensor(cloud_O, impl_->num_points, where, impl_->dtype);
  batch = std::max<std::size_t>(batch, 1);
  for (std::size_t first = 0; first < X_OG.size(); first += batch) {
    const std::size_t n = std::min(batch, X_OG.size() - first);
    const torch::Tensor X = poses_tensor(X_OG.subspan(first, n), impl_->dtype);
    const auto as = torch::TensorOptions().dtype(impl_->dtype);
    torch::Tensor d;
    if (gradient.empty()) {
      torch::NoGradGuard no_grad;
      d = impl_->module.forward({cloud, X}).toTensor();
    } else {
      // The tangent step of classifier.h at zero: t + v, R (I + [phi]x) (first order).
      const torch::Tensor xi =
          torch::zeros({static_cast<std::int64_t>(n), 6}, as).requires_grad_(true);
      const torch::Tensor v = xi.slice(1, 0, 3), phi = xi.slice(1, 3, 6);
      const torch::Tensor zero = torch::zeros({static_cast<std::int64_t>(n)}, as);
      const torch::Tensor px = phi.select(1, 0), py = phi.select(1, 1), pz = phi.select(1, 2);
      const torch::Tensor K =
          torch::stack({zero, -pz, py, pz, zero, -px, -py, px, zero}, 1).reshape({-1, 3, 3});
      const torch::Tensor R = X.slice(1, 0, 3).slice(2, 0, 3);
      const torch::Tensor t = X.slice(1, 0, 3).select(2, 3);
      const torch::Tensor top = torch::cat({R + torch::bmm(R, K), (t + v).unsqueeze(2)}, 2);
      const torch::Tensor Xi = torch::cat({top, X.slice(1, 3, 4)}, 1);
      d = impl_->module.forward({cloud, Xi}).toTensor();
      d.sum().backward();
      const torch::Tensor g = xi.grad().to(torch::kFloat64).contiguous();
      const double* gp = g.data_ptr<double>();
      for (std::size_t i = 0; i < n; ++i)
        gradient[first + i] = Eigen::Map<const refine::Tangent>(gp + 6 * i);
    }
    const torch::Tensor d64 = d.detach().to(torch::kFloat64).contiguous();
    if (d64.dim() != 1 || static_cast<std::size_t>(d64.size(0)) != n)
      fail(where, "forward() returned shape {}, expected ({})", c10::str(d64.sizes()), n);
    std::copy_n(d64.data_ptr<double>(), n, logit.begin() + static_cast<std::ptrdiff_t>(first));
  }
}

void StabilityClassifier::evaluate(std::span<const Pose> X_OG, std::span<const std::size_t> ids,
                                   const refine::Scene& scene, refine::ClassifierState* state,
                                   std::span<double> logit,
                                   std::span<refine::Tangent> gradient) const {
  (void)ids;
  (void)state;
  if (!scene.cloud_O || scene.cloud_O->empty())
    fail("classifier 'stability'", "needs the object's observed cloud (graspflow observe)");
  model_->evaluate(*scene.cloud_O, X_OG, logit, gradient);
}

// ---- VaeModel ----

struct VaeModel::Impl {
  std::filesystem::path path;
  mutable torch::jit::Module module;
  int num_points = 0, latent_size = 0;
  std::string provenance;
};

VaeModel::VaeModel(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
VaeModel::VaeModel(VaeModel&&) noexcept = default;
VaeModel& VaeModel::operator=(VaeModel&&) noexcept = default;
VaeModel::~VaeModel() = default;
int VaeModel::num_points() const { return impl_->num_points; }
int VaeModel::latent_size() const { return impl_->latent_size; }
const std::string& VaeModel::provenance() const { return impl_->provenance; }

VaeModel VaeModel::load(const std::filesystem::path& path) {
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->module = load_module(path, kVaeKind);
  if (!impl->module.hasattr("latent_size") || !impl->module.attr("latent_size").isInt())
    fail(path.string(), "VAE model without the integer attribute 'latent_size'");
  impl->num_points = static_cast<int>(impl->module.attr("num_points").toInt());
  impl->latent_size = static_cast<int>(impl->module.attr("latent_size").toInt());
  impl->provenance = provenance_of(impl->module);
  return VaeModel(std::move(impl));
}

std::vector<Pose> VaeModel::decode(std::span<const Vec3> cloud_O, std::span<const double> z) const {
  const std::string where = impl_->path.string();
  const auto L = static_cast<std::size_t>(impl_->latent_size);
  if (z.size() % L != 0) fail(where, "{} latent values is not a multiple of {}", z.size(), L);
  const torch::Tensor cloud = cloud_tensor(cloud_O, impl_->num_points, where);
  const torch::Tensor zt =
      torch::from_blob(const_cast<double*>(z.data()),
                       {static_cast<std::int64_t>(z.size() / L), static_cast<std::int64_t>(L)},
                       torch::kFloat64)
          .to(torch::kFloat32);
  torch::NoGradGuard no_grad;
  const torch::Tensor X = impl_->module.forward({cloud, zt}).toTensor();
  if (X.dim() != 3 || X.size(0) != zt.size(0) || X.size(1) != 4 || X.size(2) != 4)
    fail(where, "forward() returned shape {}, expected ({},4,4)", c10::str(X.sizes()), zt.size(0));
  std::vector<Pose> poses = tensor_poses(X);
  for (Pose& p : poses) p.linear() = refine::reorthonormalize(p.linear());
  return poses;
}

std::vector<Pose> VaeModel::sample(std::span<const Vec3> cloud_O, std::size_t n, std::uint64_t seed,
                                   std::uint64_t stream) const {
  Rng rng(seed, {0x766165 /* "vae" */, stream});
  std::vector<double> z(n * static_cast<std::size_t>(impl_->latent_size));
  for (double& v : z) v = rng.normal();
  return decode(cloud_O, z);
}

}  // namespace graspflow::learn
