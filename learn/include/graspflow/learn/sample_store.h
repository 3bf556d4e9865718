// The training samples of a model, in memory while they are few and on disk once they are many,
// so that training on millions of grasps (and their mined perturbations) keeps memory flat.
//
// Up to `memory_limit` samples a store is a vector, and an epoch's order is a permutation of it.
// Past the limit every sample goes to one of kBuckets files, the bucket drawn at random (seeded),
// and an epoch reads the buckets in a random order, each shuffled in memory as it is read: a
// two-pass external shuffle, with one bucket in memory at a time (size / 128 samples, read from
// 152-byte records: about 1.5 MB per million samples). The files live in a fresh folder under
// TMPDIR (or the system's temporary folder), removed with the store.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "graspflow/core/pose.h"
#include "graspflow/core/rng.h"
#include "graspflow/refine/classifier.h"

namespace graspflow::learn {

// One training example.
struct Sample {
  Pose X_OG;
  std::int32_t object = 0;  // index into TrainingData::objects
  std::int8_t label = 0;    // 1 = held in the shake test
  bool has_aux = false;     // aux_target is defined (positives and mined perturbations)
  refine::Tangent aux_target = refine::Tangent::Zero();  // [v in G / scale; phi]
};

// 0..n-1 in a random order (Fisher-Yates from `rng`).
std::vector<std::size_t> permutation(std::size_t n, Rng& rng);

class SampleStore {
 public:
  static constexpr std::size_t kDefaultMemoryLimit = std::size_t{1} << 18;  // 40 MB of samples
  static constexpr std::size_t kBuckets = 128;

  // `seed` draws the buckets of spilled samples.
  explicit SampleStore(std::uint64_t seed = 0, std::size_t memory_limit = kDefaultMemoryLimit);
  ~SampleStore();
  SampleStore(SampleStore&&) noexcept;
  SampleStore& operator=(SampleStore&&) noexcept;

  void add(const Sample& sample);
  void add_all(const SampleStore& other);  // every sample of `other`, in its stored order

  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  std::size_t positives() const { return positives_; }
  bool on_disk() const { return spill_ != nullptr; }
  std::filesystem::path folder() const;  // of the bucket files (empty in memory)

  // Every sample once, in an order drawn from `rng`, in consecutive batches of `batch` (the
  // last one smaller). In memory: the batches of permutation(size, rng), drawn before the first
  // call of `visit`, which may use `rng` too.
  void for_each_batch(Rng& rng, std::size_t batch,
                      const std::function<void(std::span<const Sample>)>& visit) const;
  // Every sample once in stored order (insertion order in memory, bucket by bucket on disk), in
  // blocks of at most one bucket.
  void for_each_block(const std::function<void(std::span<const Sample>)>& visit) const;
  // All samples in stored order (for sets known to be small: the VAE's held grasps).
  std::vector<Sample> read_all() const;

 private:
  struct Spill;
  void spill();
  std::size_t memory_limit_;
  Rng bucket_rng_;
  std::size_t size_ = 0, positives_ = 0;
  std::vector<Sample> memory_;
  std::unique_ptr<Spill> spill_;
};

}  // namespace graspflow::learn
