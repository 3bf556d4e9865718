#include "graspflow/learn/sample_store.h"

#include <fmt/format.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <numeric>

#include "graspflow/core/error.h"

namespace graspflow::learn {
namespace {

constexpr std::uint64_t kBucketStream = 0x62756b74;  // "bukt"
constexpr std::size_t kWriteBuffer = 256;            // samples per bucket before a write

// A sample as written to a bucket file: exact (doubles), fixed size, no padding to chance.
struct Record {
  double rotation[9];  // row-major
  double translation[3];
  double aux[6];
  std::int32_t object;
  std::int8_t label;
  std::int8_t has_aux;
  std::int16_t unused;
};
static_assert(sizeof(Record) == 152);

Record to_record(const Sample& s) {
  Record r{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r.rotation[3 * i + j] = s.X_OG.linear()(i, j);
    r.translation[i] = s.X_OG.translation()[i];
  }
  for (int k = 0; k < 6; ++k) r.aux[k] = s.aux_target[k];
  r.object = s.object;
  r.label = s.label;
  r.has_aux = s.has_aux ? 1 : 0;
  return r;
}

Sample from_record(const Record& r) {
  Sample s;
  s.X_OG = Pose::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) s.X_OG.linear()(i, j) = r.rotation[3 * i + j];
    s.X_OG.translation()[i] = r.translation[i];
  }
  for (int k = 0; k < 6; ++k) s.aux_target[k] = r.aux[k];
  s.object = r.object;
  s.label = r.label;
  s.has_aux = r.has_aux != 0;
  return s;
}

std::filesystem::path fresh_folder() {
  static std::atomic<unsigned> counter{0};
  std::error_code ec;
  const std::filesystem::path base = std::filesystem::temp_directory_path(ec);
  if (ec) {
    const char* tmpdir = std::getenv("TMPDIR");
    fail("SampleStore", "no temporary folder for the training samples (TMPDIR='{}'): {}",
         tmpdir ? tmpdir : "", ec.message());
  }
  for (;;) {
    const std::filesystem::path dir =
        base / fmt::format("graspflow-samples-{}-{}", ::getpid(), counter.fetch_add(1));
    if (std::filesystem::create_directory(dir, ec)) return dir;
    if (ec)
      fail("SampleStore", "cannot create a folder for training samples in {}: {} (set TMPDIR)",
           base.string(), ec.message());
  }
}

}  // namespace

std::vector<std::size_t> permutation(std::size_t n, Rng& rng) {
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  for (std::size_t i = n; i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
  return order;
}

// The bucket files, each written through a small buffer (opened to append, so that no more than
// one file is open at a time).
struct SampleStore::Spill {
  std::filesystem::path dir;
  std::array<std::vector<Record>, kBuckets> pending;
  std::array<std::size_t, kBuckets> written{};

  Spill() : dir(fresh_folder()) {}
  ~Spill() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
  std::filesystem::path file(std::size_t b) const { return dir / fmt::format("{:03}.bin", b); }

  void add(std::size_t b, const Sample& s) {
    pending[b].push_back(to_record(s));
    if (pending[b].size() >= kWriteBuffer) flush(b);
  }
  void flush(std::size_t b) {
    std::vector<Record>& records = pending[b];
    if (records.empty()) return;
    const std::string path = file(b).string();
    std::FILE* f = std::fopen(path.c_str(), "ab");
    const bool ok =
        f && std::fwrite(records.data(), sizeof(Record), records.size(), f) == records.size();
    const int error = errno;
    if (f && std::fclose(f) != 0 && ok)
      fail(path, "cannot write training samples: {}", std::strerror(errno));
    if (!ok) fail(path, "cannot write training samples: {}", std::strerror(error));
    written[b] += records.size();
    records.clear();
  }
  // Bucket b: what is on disk, then what is pending.
  std::vector<Sample> read(std::size_t b) const {
    std::vector<Record> records(written[b]);
    if (!records.empty()) {
      const std::string path = file(b).string();
      std::FILE* f = std::fopen(path.c_str(), "rb");
      const bool ok =
          f && std::fread(records.data(), sizeof(Record), records.size(), f) == records.size();
      if (f) std::fclose(f);
      if (!ok) fail(path, "cannot read training samples back (the file is short or gone)");
    }
    records.insert(records.end(), pending[b].begin(), pending[b].end());
    std::vector<Sample> samples;
    samples.reserve(records.size());
    for (const Record& r : records) samples.push_back(from_record(r));
    return samples;
  }
};

SampleStore::SampleStore(std::uint64_t seed, std::size_t memory_limit)
    : memory_limit_(memory_limit), bucket_rng_(seed, {kBucketStream}) {}
SampleStore::~SampleStore() = default;
SampleStore::SampleStore(SampleStore&&) noexcept = default;
SampleStore& SampleStore::operator=(SampleStore&&) noexcept = default;

std::filesystem::path SampleStore::folder() const { return spill_ ? spill_->dir : ""; }

void SampleStore::spill() {
  spill_ = std::make_unique<Spill>();
  for (const Sample& s : memory_) spill_->add(bucket_rng_.below(kBuckets), s);
  memory_.clear();
  memory_.shrink_to_fit();
}

void SampleStore::add(const Sample& sample) {
  ++size_;
  positives_ += sample.label != 0;
  if (spill_) {
    spill_->add(bucket_rng_.below(kBuckets), sample);
    return;
  }
  memory_.push_back(sample);
  if (memory_.size() > memory_limit_) spill();
}

void SampleStore::add_all(const SampleStore& other) {
  other.for_each_block([this](std::span<const Sample> block) {
    for (const Sample& s : block) add(s);
  });
}

void SampleStore::for_each_batch(Rng& rng, std::size_t batch,
                                 const std::function<void(std::span<const Sample>)>& visit) const {
  if (batch == 0) fail("SampleStore::for_each_batch", "batch size 0");
  std::vector<Sample> carry;
  if (!spill_) {
    const std::vector<std::size_t> order = permutation(memory_.size(), rng);
    for (std::size_t first = 0; first < order.size(); first += batch) {
      carry.clear();
      for (std::size_t k = first; k < std::min(order.size(), first + batch); ++k)
        carry.push_back(memory_[order[k]]);
      visit(carry);
    }
    return;
  }
  for (std::size_t b : permutation(kBuckets, rng)) {
    std::vector<Sample> bucket = spill_->read(b);
    for (std::size_t k : permutation(bucket.size(), rng)) carry.push_back(bucket[k]);
    std::size_t first = 0;
    for (; carry.size() - first >= batch; first += batch)
      visit(std::span<const Sample>(carry.data() + first, batch));
    carry.erase(carry.begin(), carry.begin() + static_cast<std::ptrdiff_t>(first));
  }
  if (!carry.empty()) visit(carry);
}

void SampleStore::for_each_block(const std::function<void(std::span<const Sample>)>& visit) const {
  if (!spill_) {
    if (!memory_.empty()) visit(memory_);
    return;
  }
  for (std::size_t b = 0; b < kBuckets; ++b) {
    const std::vector<Sample> bucket = spill_->read(b);
    if (!bucket.empty()) visit(bucket);
  }
}

std::vector<Sample> SampleStore::read_all() const {
  if (!spill_) return memory_;
  std::vector<Sample> all;
  for_each_block(
      [&](std::span<const Sample> block) { all.insert(all.end(), block.begin(), block.end()); });
  return all;
}

}  // namespace graspflow::learn
