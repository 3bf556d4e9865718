// Training the learned models from labeled shards (graspflow train stability|vae).
//
// Data: every shard of a folder (streamed one at a time), matched by object name to the object
// set it was labeled on. Objects of split "unseen" are never trained on; of the "train" objects,
// the last `validation_per_category` instances of each category are held out for validation
// (their scores pick the best epoch). Each object's cloud is what the robot sees: `clouds` renders
// of graspflow observe (observation.h) with different seeds and camera azimuths.
//
// Mining (stability, reference section 7): perturbations of every positive, labeled by our own
// simulator (the same checks and shake test as the shards): small ones (positive mining: many
// stay stable) and large ones (negative mining: hard negatives near the positives). The
// auxiliary target of a perturbed grasp is the tangent step back to the positive it came from.
// Far mining adds grasps far from any positive (FarMiningConfig), so the classifier has seen
// what lies beyond the data and does not extrapolate confidence there.
//
// Every default is in configs/train.yaml (a test checks it).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "graspflow/core/config.h"
#include "graspflow/core/pose.h"
#include "graspflow/core/progress.h"
#include "graspflow/core/rng.h"
#include "graspflow/learn/sample_store.h"
#include "graspflow/objects/object.h"
#include "graspflow/refine/classifier.h"
#include "graspflow/render/observation.h"
#include "graspflow/sim/labeler.h"

namespace graspflow::learn {

struct CloudConfig {
  int clouds = 2;                         // observations per object (different seeds and azimuths)
  double azimuth_step_deg = 22.5;         // cloud c turns the cameras by c times this
  render::ObservationConfig observation;  // cloud c uses observation.seed + c

  template <class V>
  void visit(V& v) {
    v("clouds", clouds, in_range(1, 64));
    v("azimuth_step_deg", azimuth_step_deg, in_range(-360, 360));
    v.section("observation", observation);
  }
};

struct MiningConfig {
  int per_positive = 2;  // perturbations of each positive grasp, 0 = off
  double sigma_translation_m = 0.01;
  double sigma_rotation_rad = 0.15;

  template <class V>
  void visit(V& v) {
    v("per_positive", per_positive, in_range(0, 1000));
    v("sigma_translation_m", sigma_translation_m, non_negative());
    v("sigma_rotation_rad", sigma_rotation_rad, non_negative());
  }
};

// Far-away grasps, so the classifier is confident only near what it was shown: for every
// training positive, `large_per_positive` large perturbations (Gaussian translation, uniform
// rotation), `beyond_per_positive` poses whose TCP is moved in a random direction to between
// beyond_min_m and beyond_max_m outside the object's bounding sphere (at 0.05 m no object point
// can reach the pads, which lie within 0.042 m of the TCP), and `inside_per_positive` poses pushed
// along the approach axis by inside_min_m..inside_max_m (the hand into the object). All are labeled
// by our checks and shake test like the other mined grasps; almost all are negatives (collision,
// nothing between the fingers), cheap to label and without auxiliary target.
struct FarMiningConfig {
  int large_per_positive = 1;
  double large_sigma_translation_m = 0.1;
  int beyond_per_positive = 1;
  double beyond_min_m = 0.05;
  double beyond_max_m = 0.25;
  int inside_per_positive = 1;
  double inside_min_m = 0.02;
  double inside_max_m = 0.1;

  template <class V>
  void visit(V& v) {
    v("large_per_positive", large_per_positive, in_range(0, 1000));
    v("large_sigma_translation_m", large_sigma_translation_m, non_negative());
    v("beyond_per_positive", beyond_per_positive, in_range(0, 1000));
    v("beyond_min_m", beyond_min_m, non_negative());
    v("beyond_max_m", beyond_max_m, non_negative());
    v("inside_per_positive", inside_per_positive, in_range(0, 1000));
    v("inside_min_m", inside_min_m, non_negative());
    v("inside_max_m", inside_max_m, non_negative());
  }
};

struct StabilityTrainConfig {
  // Architecture (grasp-local PointNet): the `neighbours` cloud points nearest the hand (by an
  // ellipsoidal distance about the palm and fingers), in G and divided by coordinate_scale_m, go
  // through a shared per-point MLP (point_layers), are max-pooled, joined with the cloud centroid
  // in G, and go through the head MLP (head_layers) to the logit and the 6-vector auxiliary output.
  // 96 neighbours and a 64-wide middle layer: 2.6x less per-point work than 128 and
  // {64, 128, 128}, for the refinement's 0.2 s per 1000 grasps with gradients
  // (docs/performance.md).
  int neighbours = 96;
  std::vector<int> point_layers{64, 64, 128};
  std::vector<int> head_layers{128, 64};
  double coordinate_scale_m = 0.1;
  // Optimisation.
  int epochs = 8;
  int batch = 256;
  double learning_rate = 1e-3;
  double weight_decay = 0.0;
  // Loss: bce_weight BCE (positives weighted so the classes balance) + aux_rotation_weight
  // |phi - phi*|^2 + aux_translation_weight |v - v*|^2 (v in coordinate_scale_m units); the
  // paper's weights.
  double bce_weight = 0.85;
  double aux_rotation_weight = 0.149;
  double aux_translation_weight = 0.001;
  // Scene augmentation: every sample's cloud and grasp move together by a uniform random
  // rotation (if augment_rotation) and a Gaussian translation.
  bool augment_rotation = true;
  double augment_translation_m = 0.1;
  MiningConfig positive_mining;
  MiningConfig negative_mining{2, 0.04, 0.6};
  FarMiningConfig far_mining;
  int validation_per_category = 1;

  template <class V>
  void visit(V& v) {
    v("neighbours", neighbours, in_range(1, 100000));
    v("point_layers", point_layers, positive());
    v("head_layers", head_layers, positive());
    v("coordinate_scale_m", coordinate_scale_m, positive());
    v("epochs", epochs, in_range(1, 100000));
    v("batch", batch, in_range(1, 1000000));
    v("learning_rate", learning_rate, positive());
    v("weight_decay", weight_decay, non_negative());
    v("bce_weight", bce_weight, non_negative());
    v("aux_rotation_weight", aux_rotation_weight, non_negative());
    v("aux_translation_weight", aux_translation_weight, non_negative());
    v("augment_rotation", augment_rotation);
    v("augment_translation_m", augment_translation_m, non_negative());
    v.section("positive_mining", positive_mining);
    v.section("negative_mining", negative_mining);
    v.section("far_mining", far_mining);
    v("validation_per_category", validation_per_category, in_range(0, 100000));
  }
};

struct VaeTrainConfig {
  // GraspNet's VAE on a global cloud code: a PointNet over the mean-centred cloud
  // (cloud_layers, max-pooled) conditions an MLP encoder of the grasp (9 numbers: translation,
  // first two rotation columns) and an MLP decoder of z to a unit quaternion and a translation.
  // conditioning "global": the translation is relative to the cloud's mean. "anchor": relative
  // to a cloud point, the anchor (in training the point nearest the grasp's pad centre); the
  // encoder and decoder also see the anchor's position, and a head (anchor_layers over each
  // point's feature, the code and its position) learns which points anchor held grasps (a
  // softmax over the cloud, cross-entropy weighted by anchor_weight). A sample draws its anchor
  // from that softmax by one more latent: z has latent_size + 1 entries, the last one's normal
  // quantile picks the point, so forward(points, z) keeps the contract of models.h.
  int latent_size = 2;
  std::string conditioning = "anchor";
  std::vector<int> anchor_layers{128};
  double anchor_weight = 0.02;
  std::vector<int> cloud_layers{64, 128, 256};
  std::vector<int> mlp_layers{256, 256};
  double coordinate_scale_m = 0.1;
  double kl_weight = 0.01;
  int kl_warmup_epochs = 5;  // the KL weight grows linearly to kl_weight over these
  int epochs = 30;
  int batch = 128;  // grasps of batch / 32 objects (blocks of 32 grasps of one object)
  double learning_rate = 1e-3;
  bool augment_rotation = true;  // rotates cloud and grasps together about the vertical axis
  int validation_per_category = 1;

  template <class V>
  void visit(V& v) {
    v("latent_size", latent_size, in_range(1, 1024));
    v.choice("conditioning", conditioning, {"global", "anchor"});
    v("anchor_layers", anchor_layers, positive());
    v("anchor_weight", anchor_weight, non_negative());
    v("cloud_layers", cloud_layers, positive());
    v("mlp_layers", mlp_layers, positive());
    v("coordinate_scale_m", coordinate_scale_m, positive());
    v("kl_weight", kl_weight, non_negative());
    v("kl_warmup_epochs", kl_warmup_epochs, in_range(0, 100000));
    v("epochs", epochs, in_range(1, 100000));
    v("batch", batch, in_range(1, 1000000));
    v("learning_rate", learning_rate, positive());
    v("augment_rotation", augment_rotation);
    v("validation_per_category", validation_per_category, in_range(0, 100000));
  }
};

struct TrainConfig {
  std::uint64_t seed = 1;
  CloudConfig clouds;
  StabilityTrainConfig stability;
  VaeTrainConfig vae;

  template <class V>
  void visit(V& v) {
    v("seed", seed);
    v.section("clouds", clouds);
    v.section("stability", stability);
    v.section("vae", vae);
  }
};

struct TrainingData {
  std::vector<objects::ObjectModel> objects;
  std::vector<std::vector<std::vector<Vec3>>> clouds;  // [object][cloud] -> points, O
  // The training set (on disk once large: sample_store.h), then the validation set (in memory:
  // validation_per_category objects per category, or the unseen objects).
  SampleStore train;
  std::vector<Sample> validation;
  std::size_t mined = 0;           // grasps of `train` mined (and simulated) around positives
  double mining_s = 0;             // the time their mining took (in load_training_data)
  std::string shards_description;  // folder and shard count, for the provenance
};

struct LoadOptions {
  int validation_per_category = 1;  // train objects held out for validation
  bool positives_only = false;      // keep held grasps only (the VAE)
  bool unseen_only = false;         // evaluation: only the unseen objects, all in `validation`
  // Stability training: mine around every training positive (config.stability's mining),
  // labeled by the shake test under this config (the shards' own).
  std::optional<sim::LabelConfig> mine_with;
  std::size_t memory_limit = SampleStore::kDefaultMemoryLimit;  // training samples kept in memory
  bool progress = true;
};

// Reads the shards of `shards_dir` labeled on `objects`, streamed one at a time (twice: which
// objects have data, then their samples), mines as options.mine_with asks, and renders the
// clouds of the objects used. Memory: one shard, one object's samples and the store's share.
// Fails on another shard schema, an object name not in `objects`, no shard, or (training) a
// training set without both classes (positives for the VAE).
TrainingData load_training_data(const std::filesystem::path& shards_dir,
                                std::vector<objects::ObjectModel> objects,
                                const TrainConfig& config, const LoadOptions& options);

// The grasps mined around the positives among `sources` (all of one object, `first_index` the
// index of sources[0] in its set, which keys the random streams): config.stability's positive
// and negative mining, then its far mining, labeled by `labeler` (built on `objects`), in that
// order per positive. Counts each simulated grasp into `progress`.
std::vector<Sample> mine_samples(std::span<const Sample> sources, std::uint64_t first_index,
                                 const std::vector<objects::ObjectModel>& objects,
                                 sim::Labeler& labeler, const TrainConfig& config,
                                 Progress& progress);
// The grasps mine_samples mines per positive.
std::size_t mined_per_positive(const StabilityTrainConfig& config);
// The far-away grasps of config.far_mining for positive `source` (unlabeled), drawn from `rng`.
std::vector<Sample> far_samples(const Sample& source, const objects::ObjectModel& object,
                                const FarMiningConfig& config, Rng& rng);

// One epoch of training. Stability: the BCE and auxiliary losses, validation ROC-AUC and AP.
// VAE: the control-point reconstruction (m), the KL divergence and, when anchored, the anchor
// cross-entropy. The other model's fields are unused.
struct EpochLog {
  int epoch = 0;
  double train_loss = 0, validation_loss = 0;
  double train_bce = 0, train_aux = 0;
  double validation_auc = 0, validation_ap = 0;
  double train_reconstruction_m = 0, train_kl = 0, train_anchor_ce = 0;
  double seconds = 0;
};

struct TrainOptions {
  std::filesystem::path out;      // the model (TorchScript), written atomically at the end
  std::filesystem::path log_csv;  // the training log, one row per epoch (empty: out + .log.csv)
  int threads = 2;
  bool progress = true;
};

// Fails (naming the path) unless the model, its checkpoint (out + ".checkpoint.pt") and the log
// can be written: none may be an existing folder, their folders are created and writable.
void check_train_outputs(const TrainOptions& options);

// Trains, writes the best-validation epoch's model to options.out (the latest epoch goes to
// out + ".checkpoint.pt" after every epoch) and the log. Deterministic for a seed and thread
// count.
std::vector<EpochLog> train_stability(const TrainingData& data, const TrainConfig& config,
                                      const std::string& provenance, const TrainOptions& options);
std::vector<EpochLog> train_vae(const TrainingData& data, const TrainConfig& config,
                                const std::string& provenance, const TrainOptions& options);

// The clouds of one object as TrainingData renders them (cloud c of `config`).
std::vector<Vec3> observe_cloud(const objects::ObjectModel& object, const CloudConfig& config,
                                int c, render::OffscreenRenderer* renderer = nullptr);

}  // namespace graspflow::learn
