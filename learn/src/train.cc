// The training loops of the stability classifier and the grasp VAE.
#include "graspflow/learn/train.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>
#include <tuple>

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/error.h"
#include "graspflow/core/progress.h"
#include "graspflow/learn/metrics.h"
#include "graspflow/learn/models.h"
#include "graspflow/objects/grasp_frame.h"
#include "torch_support.h"

namespace graspflow::learn {
namespace {

// Random stream ids (Rng(seed, {stream, ...})).
constexpr std::uint64_t kInitStream = 1, kEpochStream = 2, kNoiseStream = 3;

std::filesystem::path log_path(const TrainOptions& options) {
  return options.log_csv.empty() ? std::filesystem::path(options.out.string() + ".log.csv")
                                 : options.log_csv;
}

// The log's columns: the stability model's losses and ranking, or the VAE's loss terms.
void write_log(const TrainOptions& options, const std::vector<EpochLog>& log, bool vae) {
  std::string csv = vae ? "epoch,train_loss,train_reconstruction_m,train_kl,train_anchor_ce,"
                          "validation_loss,seconds\n"
                        : "epoch,train_loss,train_bce,train_aux,validation_loss,validation_auc,"
                          "validation_ap,seconds\n";
  for (const EpochLog& e : log)
    csv += vae ? fmt::format("{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.3f}\n", e.epoch,
                             e.train_loss, e.train_reconstruction_m, e.train_kl, e.train_anchor_ce,
                             e.validation_loss, e.seconds)
               : fmt::format("{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.3f}\n", e.epoch,
                             e.train_loss, e.train_bce, e.train_aux, e.validation_loss,
                             e.validation_auc, e.validation_ap, e.seconds);
  write_file_atomically(log_path(options), csv);
}

// Every object's clouds stacked (C_total, P, 3) and the first row of each object.
struct CloudStack {
  torch::Tensor points;
  std::vector<std::int64_t> first;
  int per_object = 0, num_points = 0;
};

CloudStack stack_clouds(const TrainingData& data) {
  CloudStack s;
  if (data.clouds.empty() || data.clouds[0].empty()) fail("train", "no object clouds");
  s.per_object = static_cast<int>(data.clouds[0].size());
  s.num_points = static_cast<int>(data.clouds[0][0].size());
  std::vector<torch::Tensor> all;
  for (std::size_t o = 0; o < data.clouds.size(); ++o) {
    s.first.push_back(static_cast<std::int64_t>(all.size()));
    for (const auto& cloud : data.clouds[o])
      all.push_back(cloud_tensor(cloud, s.num_points, data.objects[o].name));
  }
  s.points = torch::stack(all);
  return s;
}

// A random rigid motion of the scene: rotation (uniform, or about z only) and translation.
Pose scene_motion(Rng& rng, bool rotate, bool vertical_only, double translation_sigma) {
  Pose X = Pose::Identity();
  if (rotate)
    X.linear() = vertical_only ? Mat3(Eigen::AngleAxisd(rng.uniform(0, 2 * M_PI), Vec3::UnitZ()))
                               : rng.rotation().toRotationMatrix();
  X.translation() = rng.normal3() * translation_sigma;
  return X;
}

torch::Tensor motion_rotations(const std::vector<Pose>& M) {
  torch::Tensor R = torch::empty({static_cast<std::int64_t>(M.size()), 3, 3}, torch::kFloat64);
  for (std::size_t i = 0; i < M.size(); ++i)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R.data_ptr<double>()[i * 9 + r * 3 + c] = M[i].linear()(r, c);
  return R.to(torch::kFloat32);
}

struct Batch {
  torch::Tensor points, grasps, labels, weights, aux_target, aux_mask;
};

// The batch of `samples`; with `rng` the scene is augmented and a random cloud is used.
Batch make_batch(std::span<const Sample> samples, const CloudStack& clouds,
                 const StabilityTrainConfig& config, double pos_weight, Rng* rng) {
  const auto n = static_cast<std::int64_t>(samples.size());
  std::vector<std::int64_t> cloud_rows;
  std::vector<Pose> motion, grasps;
  torch::Tensor labels = torch::empty({n}), weights = torch::empty({n});
  torch::Tensor aux = torch::zeros({n, 6}), mask = torch::zeros({n});
  for (std::int64_t k = 0; k < n; ++k) {
    const Sample& s = samples[static_cast<std::size_t>(k)];
    const std::int64_t c =
        rng ? static_cast<std::int64_t>(rng->below(static_cast<std::uint64_t>(clouds.per_object)))
            : 0;
    cloud_rows.push_back(clouds.first[static_cast<std::size_t>(s.object)] + c);
    motion.push_back(
        rng ? scene_motion(*rng, config.augment_rotation, false, config.augment_translation_m)
            : Pose::Identity());
    grasps.push_back(motion.back() * s.X_OG);
    labels[k] = static_cast<float>(s.label);
    weights[k] = s.label ? static_cast<float>(pos_weight) : 1.0f;
    if (s.has_aux) {
      mask[k] = 1.0f;
      for (int j = 0; j < 6; ++j) aux[k][j] = static_cast<float>(s.aux_target[j]);
    }
  }
  Batch b;
  const torch::Tensor points = clouds.points.index_select(0, torch::tensor(cloud_rows));
  if (rng) {
    torch::Tensor t = torch::empty({n, 1, 3}, torch::kFloat64);
    for (std::int64_t k = 0; k < n; ++k)
      for (int j = 0; j < 3; ++j) t[k][0][j] = motion[static_cast<std::size_t>(k)].translation()[j];
    b.points = torch::bmm(points, motion_rotations(motion).transpose(1, 2)) + t.to(torch::kFloat32);
  } else {
    b.points = points;
  }
  b.grasps = poses_tensor(grasps);
  b.labels = labels;
  b.weights = weights;
  b.aux_target = aux;
  b.aux_mask = mask;
  return b;
}

struct LossParts {
  torch::Tensor total, bce, aux;
};

LossParts stability_loss(torch::jit::Module& m, const Batch& b, const StabilityTrainConfig& c) {
  const auto out = m.run_method("score", b.points, b.grasps).toTuple();
  const torch::Tensor logit = out->elements()[0].toTensor();
  const torch::Tensor aux = out->elements()[1].toTensor();
  const torch::Tensor bce =
      (torch::binary_cross_entropy_with_logits(logit, b.labels, {}, {}, at::Reduction::None) *
       b.weights)
          .sum() /
      b.weights.sum();
  const torch::Tensor diff2 = (aux - b.aux_target).pow(2);
  const torch::Tensor per_sample = c.aux_translation_weight * diff2.slice(1, 0, 3).sum(1) +
                                   c.aux_rotation_weight * diff2.slice(1, 3, 6).sum(1);
  const torch::Tensor aux_loss = (per_sample * b.aux_mask).sum() / b.aux_mask.sum().clamp_min(1);
  return {c.bce_weight * bce + aux_loss, bce, aux_loss};
}

std::vector<torch::Tensor> parameters(const torch::jit::Module& m) {
  std::vector<torch::Tensor> p;
  for (const torch::Tensor& t : m.parameters()) p.push_back(t);
  return p;
}

// The samples in blocks of kVaeBlock grasps of one object, blocks shuffled: a batch then spans
// batch / kVaeBlock objects, and the cloud code (the costly part) runs once per object in it.
constexpr std::size_t kVaeBlock = 32;
std::vector<std::size_t> object_blocks(const std::vector<Sample>& samples, Rng& rng) {
  std::map<std::int32_t, std::vector<std::size_t>> by_object;
  for (std::size_t i : permutation(samples.size(), rng)) by_object[samples[i].object].push_back(i);
  std::vector<std::vector<std::size_t>> blocks;
  for (auto& [object, members] : by_object)
    for (std::size_t b = 0; b < members.size(); b += kVaeBlock)
      blocks.emplace_back(
          members.begin() + static_cast<std::ptrdiff_t>(b),
          members.begin() + static_cast<std::ptrdiff_t>(std::min(members.size(), b + kVaeBlock)));
  std::vector<std::size_t> order;
  for (std::size_t b : permutation(blocks.size(), rng))
    order.insert(order.end(), blocks[b].begin(), blocks[b].end());
  return order;
}

void set_provenance(torch::jit::Module& m, const std::string& provenance) {
  m.setattr("provenance", provenance);
}

void report_stability_epoch(const EpochLog& e, int epochs) {
  notice("", fmt::format("stability epoch {}/{}  loss {:.4f} (bce {:.4f} aux {:.4f})  validation "
                         "loss {:.4f} auc {:.4f} ap {:.4f}  {:.1f} s",
                         e.epoch, epochs, e.train_loss, e.train_bce, e.train_aux, e.validation_loss,
                         e.validation_auc, e.validation_ap, e.seconds));
}

void report_vae_epoch(const EpochLog& e, int epochs) {
  notice("", fmt::format("vae epoch {}/{}  loss {:.4f} (reconstruction {:.4f} m, kl {:.3f}, "
                         "anchor {:.3f})  validation loss {:.4f}  {:.1f} s",
                         e.epoch, epochs, e.train_loss, e.train_reconstruction_m, e.train_kl,
                         e.train_anchor_ce, e.validation_loss, e.seconds));
}

// The cloud point nearest the grasp's pad centre: the anchor of an anchored VAE (the model's
// anchor_index() does the same in TorchScript).
Vec3 nearest_point(const std::vector<Vec3>& cloud, const Pose& X_OG) {
  const Vec3 tcp = X_OG * Vec3(0, 0, grasp_frame::kTcpZ);
  return *std::min_element(cloud.begin(), cloud.end(), [&](const Vec3& a, const Vec3& b) {
    return (a - tcp).squaredNorm() < (b - tcp).squaredNorm();
  });
}

// Data-dependent start for the VAE's decoder: its output layer begins at the training grasps'
// mean (Markley's quaternion average, mean offset from the cloud centre or the anchor) with
// small weights, so z only has to modulate it. From a random start the control-point loss has
// poor local minima (a hand pointing away from the object fits the fingers and gives up the
// palm).
void start_at_mean_grasp(torch::jit::Module& m, const TrainingData& data,
                         const std::vector<Sample>& train, const VaeTrainConfig& c) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
  Vec3 offset = Vec3::Zero();
  for (const Sample& s : train) {
    const Eigen::Quaterniond q(s.X_OG.linear());
    const Eigen::Vector4d v(q.w(), q.x(), q.y(), q.z());
    M += v * v.transpose();
    const std::vector<Vec3>& cloud = data.clouds[static_cast<std::size_t>(s.object)][0];
    Vec3 origin = Vec3::Zero();
    if (c.conditioning == "anchor") {
      origin = nearest_point(cloud, s.X_OG);
    } else {
      for (const Vec3& p : cloud) origin += p;
      origin /= static_cast<double>(cloud.size());
    }
    offset += (s.X_OG.translation() - origin) / c.coordinate_scale_m;
  }
  offset /= static_cast<double>(train.size());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(M);
  const Eigen::Vector4d q = eig.eigenvectors().col(3);
  const std::string last = fmt::format("d{}", c.mlp_layers.size());
  torch::NoGradGuard no_grad;
  torch::Tensor w = m.attr(last + "_w").toTensor(), b = m.attr(last + "_b").toTensor();
  w.mul_(0.1);
  for (int k = 0; k < 4; ++k) b[k] = q[k];
  for (int k = 0; k < 3; ++k) b[4 + k] = offset[k];
}

}  // namespace

void check_train_outputs(const TrainOptions& options) {
  if (options.out.empty()) fail("train", "no output model path (--out)");
  // A folder under any of the names would fail the last write, after the checkpoint and the log
  // were written: refused before any work.
  for (const std::filesystem::path& path :
       {options.out, std::filesystem::path(options.out.string() + ".checkpoint.pt"),
        log_path(options)}) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec))
      fail(path.string(), "is a folder: give a file name for the model (--out MODEL.pt) and log");
    require_writable_dir(path.has_parent_path() ? path.parent_path() : ".", true);
  }
}

std::vector<EpochLog> train_stability(const TrainingData& data, const TrainConfig& config,
                                      const std::string& provenance, const TrainOptions& options) {
  validate_config(config);
  check_train_outputs(options);
  const StabilityTrainConfig& c = config.stability;
  const std::size_t positives = data.train.positives();
  if (positives == 0 || positives == data.train.size())
    fail("train stability", "the training set needs both classes ({} of {} held)", positives,
         data.train.size());
  const double pos_weight =
      static_cast<double>(data.train.size() - positives) / static_cast<double>(positives);
  set_torch_threads(options.threads);
  const CloudStack clouds = stack_clouds(data);
  Rng init(config.seed, {kInitStream});
  torch::jit::Module m = build_stability_module(c, clouds.num_points, init);
  set_provenance(m, provenance);
  torch::optim::Adam optimizer(
      parameters(m), torch::optim::AdamOptions(c.learning_rate).weight_decay(c.weight_decay));

  std::vector<EpochLog> log;
  std::string best_bytes;
  double best_score = -std::numeric_limits<double>::infinity();
  const std::size_t batches = (data.train.size() + static_cast<std::size_t>(c.batch) - 1) /
                              static_cast<std::size_t>(c.batch);
  Progress progress("train stability", batches * static_cast<std::size_t>(c.epochs),
                    options.progress);
  for (int epoch = 1; epoch <= c.epochs; ++epoch) {
    const auto start = std::chrono::steady_clock::now();
    Rng rng(config.seed, {kEpochStream, static_cast<std::uint64_t>(epoch)});
    EpochLog e;
    e.epoch = epoch;
    m.train();
    data.train.for_each_batch(
        rng, static_cast<std::size_t>(c.batch), [&](std::span<const Sample> batch) {
          const Batch b = make_batch(batch, clouds, c, pos_weight, &rng);
          optimizer.zero_grad();
          const LossParts loss = stability_loss(m, b, c);
          loss.total.backward();
          optimizer.step();
          const double w =
              static_cast<double>(batch.size()) / static_cast<double>(data.train.size());
          e.train_loss += w * loss.total.item<double>();
          e.train_bce += w * loss.bce.item<double>();
          e.train_aux += w * loss.aux.item<double>();
          progress.add();
        });
    // Validation: every held-out grasp, its object's first cloud, no augmentation.
    m.eval();
    e.validation_auc = e.validation_ap = e.validation_loss = std::nan("");
    if (!data.validation.empty()) {
      torch::NoGradGuard no_grad;
      std::vector<double> scores;
      std::vector<std::int8_t> labels;
      double loss_sum = 0;
      for (std::size_t first = 0; first < data.validation.size(); first += 1024) {
        const std::span<const Sample> chunk(
            data.validation.data() + first,
            std::min<std::size_t>(1024, data.validation.size() - first));
        const Batch b = make_batch(chunk, clouds, c, pos_weight, nullptr);
        const auto out = m.run_method("score", b.points, b.grasps).toTuple();
        const torch::Tensor logit = out->elements()[0].toTensor().to(torch::kFloat64).contiguous();
        loss_sum += torch::binary_cross_entropy_with_logits(logit.to(torch::kFloat32), b.labels, {},
                                                            {}, at::Reduction::Sum)
                        .item<double>();
        scores.insert(scores.end(), logit.data_ptr<double>(),
                      logit.data_ptr<double>() + chunk.size());
        for (const Sample& s : chunk) labels.push_back(s.label);
      }
      e.validation_loss = loss_sum / static_cast<double>(data.validation.size());
      e.validation_auc = roc_auc(scores, labels);
      e.validation_ap = average_precision(scores, labels);
    }
    e.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    log.push_back(e);
    if (options.progress) report_stability_epoch(e, c.epochs);
    const std::string bytes = module_bytes(m);
    write_file_atomically(options.out.string() + ".checkpoint.pt", bytes);
    write_log(options, log, false);
    // Best epoch by validation AUC (the last epoch when there is no validation set).
    const double score = std::isnan(e.validation_auc) ? epoch : e.validation_auc;
    if (score > best_score) {
      best_score = score;
      best_bytes = bytes;
    }
  }
  progress.finish();
  write_file_atomically(options.out, best_bytes);
  return log;
}

std::vector<EpochLog> train_vae(const TrainingData& data, const TrainConfig& config,
                                const std::string& provenance, const TrainOptions& options) {
  validate_config(config);
  check_train_outputs(options);
  const VaeTrainConfig& c = config.vae;
  if (data.train.empty()) fail("train vae", "no positive grasps to train on");
  const std::vector<Sample> train = data.train.read_all();  // held grasps only: few
  set_torch_threads(options.threads);
  const CloudStack clouds = stack_clouds(data);
  Rng init(config.seed, {kInitStream});
  torch::jit::Module m = build_vae_module(c, clouds.num_points, init);
  set_provenance(m, provenance);
  start_at_mean_grasp(m, data, train, c);
  torch::optim::Adam optimizer(parameters(m), torch::optim::AdamOptions(c.learning_rate));
  const auto L = static_cast<std::int64_t>(c.latent_size);  // the continuous latents
  const bool anchored = c.conditioning == "anchor";

  // Loss of the grasps `idx` (any objects): per object, the cloud code once, then the grasps.
  auto batch_loss = [&](const std::vector<Sample>& samples, std::span<const std::size_t> idx,
                        Rng* rng) {
    std::map<std::int32_t, std::vector<std::size_t>> by_object;
    for (std::size_t i : idx) by_object[samples[i].object].push_back(i);
    torch::Tensor recon = torch::zeros({}), kl = torch::zeros({}), anchor_ce = torch::zeros({});
    for (const auto& [object, members] : by_object) {
      const std::int64_t row = clouds.first[static_cast<std::size_t>(object)] +
                               (rng ? static_cast<std::int64_t>(
                                          rng->below(static_cast<std::uint64_t>(clouds.per_object)))
                                    : 0);
      const Pose M = rng ? scene_motion(*rng, c.augment_rotation, true, 0.0) : Pose::Identity();
      std::vector<Pose> grasps;
      for (std::size_t i : members) grasps.push_back(M * samples[i].X_OG);
      const torch::Tensor R = motion_rotations({M})[0];
      const torch::Tensor points = torch::matmul(clouds.points[row], R.t());
      const torch::Tensor target = poses_tensor(grasps);
      torch::Tensor f, mean, stats, anchors;
      if (anchored) {
        const auto features = m.run_method("cloud_features", points).toTuple();
        f = features->elements()[0].toTensor();
        mean = features->elements()[1].toTensor();
        const torch::Tensor index = m.run_method("anchor_index", points, target).toTensor();
        anchors = points.index_select(0, index);
        anchor_ce =
            anchor_ce -
            torch::log_softmax(features->elements()[2].toTensor(), 0).index_select(0, index).sum();
        stats = m.run_method("encode_at", f, mean, anchors, target).toTensor();
      } else {
        const auto code = m.run_method("cloud_code", points).toTuple();
        f = code->elements()[0].toTensor();
        mean = code->elements()[1].toTensor();
        stats = m.run_method("encode_code", f, mean, target).toTensor();
      }
      const torch::Tensor mu = stats.slice(1, 0, L), logvar = stats.slice(1, L, 2 * L);
      torch::Tensor z = mu;
      if (rng) {
        torch::Tensor eps = torch::empty_like(mu);
        float* p = eps.data_ptr<float>();
        for (std::int64_t k = 0; k < eps.numel(); ++k) p[k] = static_cast<float>(rng->normal());
        z = mu + torch::exp(0.5 * logvar) * eps;
      }
      const torch::Tensor predicted =
          anchored ? m.run_method("decode_at", f, mean, anchors, z).toTensor()
                   : m.run_method("decode_code", f, mean, z).toTensor();
      recon = recon + control_point_l1(predicted, target).sum();
      kl = kl + (-0.5 * (1 + logvar - mu.pow(2) - logvar.exp()).sum(1)).sum();
    }
    const double n = static_cast<double>(idx.size());
    return std::tuple{recon / n, kl / n, anchor_ce / n};
  };

  std::vector<EpochLog> log;
  std::string best_bytes;
  double best_loss = std::numeric_limits<double>::infinity();
  const std::size_t batches =
      (train.size() + static_cast<std::size_t>(c.batch) - 1) / static_cast<std::size_t>(c.batch);
  Progress progress("train vae", batches * static_cast<std::size_t>(c.epochs), options.progress);
  for (int epoch = 1; epoch <= c.epochs; ++epoch) {
    const auto start = std::chrono::steady_clock::now();
    Rng rng(config.seed, {kEpochStream, static_cast<std::uint64_t>(epoch)});
    const std::vector<std::size_t> order = object_blocks(train, rng);
    EpochLog e;
    e.epoch = epoch;
    // KL warm-up: the weight grows linearly to kl_weight over the first kl_warmup_epochs, so
    // the decoder learns to use z before the prior pulls the posterior onto it.
    const double kl_weight =
        c.kl_weight * std::min(1.0, static_cast<double>(epoch) / std::max(1, c.kl_warmup_epochs));
    for (std::size_t first = 0; first < order.size(); first += static_cast<std::size_t>(c.batch)) {
      const std::span<const std::size_t> idx(
          order.data() + first,
          std::min<std::size_t>(static_cast<std::size_t>(c.batch), order.size() - first));
      optimizer.zero_grad();
      const auto [recon, kl, anchor_ce] = batch_loss(train, idx, &rng);
      const torch::Tensor loss = recon + kl_weight * kl + c.anchor_weight * anchor_ce;
      loss.backward();
      optimizer.step();
      const double w = static_cast<double>(idx.size()) / static_cast<double>(order.size());
      e.train_loss += w * loss.item<double>();
      e.train_reconstruction_m += w * recon.item<double>();  // control-point L1
      e.train_kl += w * kl.item<double>();
      e.train_anchor_ce += w * anchor_ce.item<double>();
      progress.add();
    }
    e.validation_auc = e.validation_ap = e.validation_loss = std::nan("");
    if (!data.validation.empty()) {
      torch::NoGradGuard no_grad;
      std::vector<std::size_t> idx(data.validation.size());
      std::iota(idx.begin(), idx.end(), 0);
      Rng noise(config.seed, {kNoiseStream});
      const auto [recon, kl, anchor_ce] = batch_loss(data.validation, idx, &noise);
      e.validation_loss = (recon + c.kl_weight * kl + c.anchor_weight * anchor_ce).item<double>();
    }
    e.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    log.push_back(e);
    if (options.progress) report_vae_epoch(e, c.epochs);
    const std::string bytes = module_bytes(m);
    write_file_atomically(options.out.string() + ".checkpoint.pt", bytes);
    write_log(options, log, true);
    const double score = std::isnan(e.validation_loss) ? -epoch : e.validation_loss;
    if (score < best_loss) {
      best_loss = score;
      best_bytes = bytes;
    }
  }
  progress.finish();
  write_file_atomically(options.out, best_bytes);
  return log;
}

}  // namespace graspflow::learn
