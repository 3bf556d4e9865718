// The training set's store: in memory while small, spilled to bucket files past its limit, every
// sample once per epoch either way, well mixed, exact on disk, and the same training data from
// the shards whether it spills or not.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>

#include "graspflow/core/rng.h"
#include "graspflow/learn/sample_store.h"
#include "graspflow/learn/train.h"
#include "graspflow/objects/object_io.h"
#include "test_support.h"

namespace graspflow::learn {
namespace {

// Sample k: object k, a pose and an auxiliary target that encode k (k in both and a random
// rotation, so a round trip through a file must keep every bit).
Sample numbered(std::size_t k) {
  Rng rng(11, {k});
  Sample s;
  s.X_OG = Pose::Identity();
  s.X_OG.linear() = rng.rotation().toRotationMatrix();
  s.X_OG.translation() = rng.normal3() + Vec3(static_cast<double>(k), 0, 0);
  s.object = static_cast<std::int32_t>(k);
  s.label = static_cast<std::int8_t>(k % 3 == 0);
  s.has_aux = k % 2 == 0;
  s.aux_target = refine::Tangent::Constant(static_cast<double>(k) * 0.5);
  return s;
}

bool same(const Sample& a, const Sample& b) {
  return a.X_OG.matrix() == b.X_OG.matrix() && a.object == b.object && a.label == b.label &&
         a.has_aux == b.has_aux && a.aux_target == b.aux_target;
}

// The samples of one epoch, in order, checking the batch sizes.
std::vector<Sample> epoch(const SampleStore& store, std::uint64_t seed, std::size_t batch) {
  Rng rng(seed, {1});
  std::vector<Sample> seen;
  std::size_t batches = 0, short_batches = 0;
  store.for_each_batch(rng, batch, [&](std::span<const Sample> b) {
    ++batches;
    if (b.size() != batch) ++short_batches;
    EXPECT_LE(b.size(), batch);
    seen.insert(seen.end(), b.begin(), b.end());
  });
  EXPECT_EQ(batches, (store.size() + batch - 1) / batch);
  EXPECT_LE(short_batches, 1u) << "only the last batch is short";
  return seen;
}

void expect_each_once(const std::vector<Sample>& seen, std::size_t n) {
  ASSERT_EQ(seen.size(), n);
  std::vector<int> count(n, 0);
  for (const Sample& s : seen) {
    ASSERT_GE(s.object, 0);
    ASSERT_LT(static_cast<std::size_t>(s.object), n);
    EXPECT_TRUE(same(s, numbered(static_cast<std::size_t>(s.object)))) << "sample " << s.object;
    ++count[static_cast<std::size_t>(s.object)];
  }
  EXPECT_EQ(std::count(count.begin(), count.end(), 1), static_cast<std::ptrdiff_t>(n));
}

TEST(SampleStore, InMemoryAnEpochIsAPermutationInBatches) {
  SampleStore store(7, 1000);
  for (std::size_t k = 0; k < 1000; ++k) store.add(numbered(k));
  EXPECT_FALSE(store.on_disk());
  EXPECT_EQ(store.size(), 1000u);
  EXPECT_EQ(store.positives(), 334u);  // k % 3 == 0
  const std::vector<Sample> seen = epoch(store, 1, 64);
  expect_each_once(seen, 1000);
  // The order is permutation(1000, rng) of the stored order.
  Rng rng(1, {1});
  const std::vector<std::size_t> order = permutation(1000, rng);
  for (std::size_t i = 0; i < 1000; ++i)
    EXPECT_EQ(seen[i].object, static_cast<std::int32_t>(order[i]));
}

TEST(SampleStore, PastItsLimitItSpillsToDiskExactlyAndMixesWell) {
  const std::size_t n = 50000;  // 390 per bucket: most written to the files
  std::filesystem::path folder;
  {
    SampleStore store(7, 500);
    for (std::size_t k = 0; k < n; ++k) store.add(numbered(k));
    ASSERT_TRUE(store.on_disk());
    EXPECT_EQ(store.size(), n);
    EXPECT_EQ(store.positives(), (n + 2) / 3);
    // Its files are in a folder of its own under the temporary folder.
    folder = store.folder();
    EXPECT_EQ(folder.parent_path(), std::filesystem::temp_directory_path());
    EXPECT_FALSE(std::filesystem::is_empty(folder));

    const std::vector<Sample> first = epoch(store, 1, 256);
    expect_each_once(first, n);
    EXPECT_TRUE(std::equal(first.begin(), first.end(), epoch(store, 1, 256).begin(), same))
        << "the same seed gives the same order";
    const std::vector<Sample> second = epoch(store, 2, 256);
    expect_each_once(second, n);
    EXPECT_FALSE(std::equal(first.begin(), first.end(), second.begin(), same));

    // Well mixed: insertion index against position is uncorrelated, and the first tenth of the
    // epoch draws evenly from the whole insertion range.
    double sxy = 0, sx = 0, sy = 0, sxx = 0, syy = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double x = static_cast<double>(i), y = first[i].object;
      sx += x, sy += y, sxy += x * y, sxx += x * x, syy += y * y;
    }
    const double cov = sxy / n - sx * sy / n / n;
    const double correlation =
        cov / std::sqrt((sxx / n - sx * sx / n / n) * (syy / n - sy * sy / n / n));
    EXPECT_LT(std::abs(correlation), 0.05);
    std::vector<int> deciles(10, 0);
    for (std::size_t i = 0; i < n / 10; ++i)
      ++deciles[static_cast<std::size_t>(first[i].object) * 10 / n];
    for (int d : deciles) EXPECT_NEAR(d, n / 100, n / 100 * 0.35) << "a decile of the insertions";

    // Stored order and read_all hold every sample once too; add_all copies them.
    expect_each_once(store.read_all(), n);
    SampleStore copy(3, 100000);
    copy.add_all(store);
    EXPECT_FALSE(copy.on_disk());
    expect_each_once(copy.read_all(), n);
  }
  EXPECT_FALSE(std::filesystem::exists(folder)) << "the store removes its files";
}

TEST(SampleStore, ABadTemporaryFolderIsNamedWhenItSpills) {
  testing::TempDir dir;
  const std::filesystem::path not_a_folder = dir.path() / "file";
  std::ofstream(not_a_folder) << "x";
  const char* old = std::getenv("TMPDIR");
  const std::string saved = old ? old : "";
  ::setenv("TMPDIR", not_a_folder.c_str(), 1);
  SampleStore store(1, 2);
  std::string message;
  try {
    for (std::size_t k = 0; k < 4; ++k) store.add(numbered(k));
  } catch (const std::exception& e) {
    message = e.what();
  }
  if (old)
    ::setenv("TMPDIR", saved.c_str(), 1);
  else
    ::unsetenv("TMPDIR");
  EXPECT_CONTAINS(message, "TMPDIR='" + not_a_folder.string() + "'");
}

}  // namespace
}  // namespace graspflow::learn
