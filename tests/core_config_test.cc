// Strict configuration loading, atomic outputs, seeded randomness and HDF5 round trips.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/config.h"
#include "graspflow/core/h5.h"
#include "graspflow/core/pose.h"
#include "graspflow/core/rng.h"
#include "test_support.h"

namespace graspflow {
namespace {

struct Inner {
  double length_m = 0.5;
  std::vector<std::string> names{"a", "b"};
  template <class V>
  void visit(V& v) {
    v("length_m", length_m, positive());
    v("names", names);
  }
};

struct Outer {
  int count = 3;
  bool verbose = false;
  std::string mode = "fast";
  std::array<double, 3> axis{1, 0, 0};
  Inner inner;
  template <class V>
  void visit(V& v) {
    v("count", count, in_range(1, 10));
    v("verbose", verbose);
    v.choice("mode", mode, {"fast", "slow"});
    v("axis", axis);
    v.section("inner", inner);
  }
};

std::string load_error(const std::string& text) {
  Outer config;
  return testing::error_of([&] { load_config_text(text, "test.yaml", config); });
}

TEST(Config, LoadsValuesOverDefaults) {
  Outer config;
  load_config_text("count: 7\ninner:\n  length_m: 0.25\n", "test.yaml", config);
  EXPECT_EQ(config.count, 7);
  EXPECT_EQ(config.inner.length_m, 0.25);
  EXPECT_EQ(config.mode, "fast");  // untouched default
  EXPECT_EQ(config.inner.names, (std::vector<std::string>{"a", "b"}));
}

TEST(Config, UnknownKeyNamesFileLineAndKey) {
  const std::string error = load_error("count: 2\ninner:\n  length_m: 1\n  lenght_m: 2\n");
  EXPECT_CONTAINS(error, "test.yaml:4");
  EXPECT_CONTAINS(error, "inner.lenght_m");
}

// A removed field listed as retired: configs stored with it (in older outputs) still load, its
// value ignored whatever it is; it is never written; a key never known still fails.
struct WithRetired {
  double kept = 1.0;
  Inner inner;
  template <class V>
  void visit(V& v) {
    v("kept", kept);
    v.retired("removed");
    v.section("inner", inner);
  }
};

TEST(Config, RetiredKeyLoadsIgnoredAndIsNotWritten) {
  WithRetired config;
  load_config_text("kept: 2\nremoved: 1\n", "old.yaml", config);
  EXPECT_EQ(config.kept, 2);
  load_config_text("removed: [a, b]\n", "old.yaml", config);  // any value
  load_config_text("removed:\n  deeper: 3\n", "old.yaml", config);
  EXPECT_EQ(config_to_yaml(WithRetired{}).find("removed"), std::string::npos);
  validate_config(config);
  EXPECT_THROW_MESSAGE(load_config_text("kept: 2\nremovd: 1\n", "typo.yaml", config), "typo.yaml:2",
                       "unknown key 'removd'");
  // Retired in one section only: the same key elsewhere is unknown.
  EXPECT_THROW_MESSAGE(load_config_text("inner:\n  removed: 1\n", "other.yaml", config),
                       "other.yaml:2", "unknown key 'inner.removed'");
}

TEST(Config, WrongTypeAndRangeAndChoiceAreErrors) {
  EXPECT_CONTAINS(load_error("count: many\n"), "test.yaml:1: count: expected an integer");
  EXPECT_CONTAINS(load_error("count: 2.5\n"), "count");
  EXPECT_CONTAINS(load_error("\ncount: 11\n"), "test.yaml:2: count: must be in [1, 10]");
  EXPECT_CONTAINS(load_error("inner:\n  length_m: 0\n"), "inner.length_m: must be > 0");
  EXPECT_CONTAINS(load_error("mode: medium\n"), "'medium' is not one of: fast, slow");
  EXPECT_CONTAINS(load_error("axis: [1, 2]\n"), "expected a list of 3 values");
  EXPECT_CONTAINS(load_error("inner: 3\n"), "expected a mapping");
  EXPECT_CONTAINS(load_error("inner:\n  length_m: .nan\n"), "finite");
}

TEST(Config, DuplicateKeyIsAnErrorNamingFileAndLine) {
  // yaml-cpp alone keeps the first value and drops the second without a word.
  std::string error = load_error("count: 2\nmode: slow\ncount: 3\n");
  EXPECT_CONTAINS(error, "test.yaml:3");
  EXPECT_CONTAINS(error, "duplicate key 'count' (first at line 1)");
  error = load_error("inner:\n  length_m: 1\n  names: [x]\n  length_m: 2\n");
  EXPECT_CONTAINS(error, "test.yaml:4");
  EXPECT_CONTAINS(error, "duplicate key 'inner.length_m' (first at line 2)");
  error = load_error("inner:\n  length_m: 1\ninner:\n  length_m: 2\n");
  EXPECT_CONTAINS(error, "test.yaml:3: duplicate key 'inner'");
}

struct Seeded {
  std::uint64_t seed = 1;
  int count = 3;
  template <class V>
  void visit(V& v) {
    v("seed", seed);
    v("count", count);
  }
};

TEST(Config, IntegersOutOfTheirTypeAreErrorsNotClampedOrWrapped) {
  struct Case {
    const char *text, *field, *value;
  };
  for (const Case& c : {Case{"seed: -1\n", "seed", "'-1'"},
                        Case{"seed: 18446744073709551616\n", "seed", "'18446744073709551616'"},
                        Case{"count: 4294967296\n", "count", "'4294967296'"},
                        Case{"count: 2147483648\n", "count", "'2147483648'"}}) {
    const char* text = c.text;
    SCOPED_TRACE(text);
    Seeded config;
    EXPECT_THROW_MESSAGE(load_config_text(text, "test.yaml", config), "test.yaml:1", c.field,
                         "expected an integer", c.value);
    EXPECT_EQ(config.seed, 1u) << text;
    EXPECT_EQ(config.count, 3) << text;
  }
  Seeded config;
  load_config_text("seed: 18446744073709551615\ncount: -2147483648\n", "test.yaml", config);
  EXPECT_EQ(config.seed, 18446744073709551615u);
  EXPECT_EQ(config.count, -2147483647 - 1);
}

TEST(Config, SyntaxErrorNamesFileAndLine) {
  const std::string error = load_error("count: 2\ninner: [1, 2\n");
  EXPECT_CONTAINS(error, "test.yaml:");
  EXPECT_CONTAINS(error, "YAML syntax error");
}

TEST(Config, DumpReadsBackToTheSameValues) {
  Outer config;
  config.count = 9;
  config.inner.length_m = 0.004;
  config.axis = {0, 0.1, 0.7};
  const std::string yaml = config_to_yaml(config);
  EXPECT_CONTAINS(yaml, "length_m: 0.004\n") << "shortest round-trip text";
  Outer back;
  load_config_text(yaml, "dump.yaml", back);
  EXPECT_EQ(config_to_yaml(back), yaml);
  EXPECT_EQ(back.axis[2], 0.7);
}

// A dataset's identity holds its config's non-default values (issue 24 item 1).
TEST(Config, ChangesAreTheNonDefaultValuesOnly) {
  Outer config;
  EXPECT_EQ(config_changes_yaml(config), "");
  config.count = 9;
  config.inner.names = {"c"};
  const std::string changes = config_changes_yaml(config);
  EXPECT_EQ(changes, "count: 9\ninner:\n  names: [c]\n");
  // Read over the defaults, the changes are the config again.
  Outer back;
  load_config_text(changes, "changes.yaml", back);
  EXPECT_EQ(config_to_yaml(back), config_to_yaml(config));
}

// Stored configs are compared as today's code reads them: a field missing from an old output (it
// was added since, with a default that keeps the old behaviour) or a retired one is no
// difference; a changed value is, named by its field.
TEST(Config, StoredConfigsDifferOnlyInValues) {
  const std::string today = config_to_yaml(Outer{});
  std::string without_names = today;
  const std::string names_line = "  names: [a, b]\n";
  ASSERT_NE(without_names.find(names_line), std::string::npos) << today;
  without_names.erase(without_names.find(names_line), names_line.size());
  EXPECT_EQ(config_difference<Outer>(without_names, "old.yaml", today, "new.yaml"), "");
  EXPECT_EQ(config_difference<Outer>("count: 3\n", "old.yaml", today, "new.yaml"), "");
  EXPECT_EQ(config_difference<Outer>("inner:\n  length_m: 0.25\n", "old.yaml", today, "new.yaml"),
            "inner.length_m: 0.25 vs 0.5");
  EXPECT_EQ(config_difference<Outer>(today, "old.yaml", "axis: [0, 1, 0]\n", "new.yaml"),
            "axis: [1, 0, 0] vs [0, 1, 0]");
  EXPECT_THROW_MESSAGE(config_difference<Outer>("cuont: 3\n", "old.yaml", today, "new.yaml"),
                       "old.yaml:1", "unknown key 'cuont'");
}

TEST(Config, ValidatorChecksValuesSetInCode) {
  Outer config;
  config.count = 0;
  EXPECT_THROW_MESSAGE(validate_config(config), "count", "must be in [1, 10]", "got 0");
  config.count = 2;
  config.mode = "other";
  EXPECT_THROW_MESSAGE(validate_config(config), "mode", "'other'", "not one of: fast, slow");
}

TEST(AtomicOutput, NothingVisibleUntilCommitted) {
  const testing::TempDir dir;
  const auto target = dir / "out.txt";
  {
    AtomicOutput out(target);
    std::ofstream(out.temp_path()) << "partial";
    EXPECT_FALSE(std::filesystem::exists(target));
  }  // destroyed without commit: the temporary file goes too
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
  write_file_atomically(target, "whole");
  std::ifstream in(target);
  std::string text;
  in >> text;
  EXPECT_EQ(text, "whole");
  EXPECT_THROW_MESSAGE(AtomicOutput(dir / "missing" / "x.txt"), (dir / "missing").string(),
                       "output folder does not exist");
}

TEST(Rng, StreamsAreReproducibleAndIndependent) {
  Rng a(42, {1, 2}), b(42, {1, 2}), c(42, {1, 3});
  const double first = a.uniform();
  EXPECT_EQ(first, b.uniform());
  EXPECT_NE(first, c.uniform());
  // Moments of the distributions.
  Rng r(7, {0});
  double sum = 0, sum_sq = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = r.normal();
    sum += x;
    sum_sq += x * x;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum_sq / n, 1.0, 0.01);
  // Uniform rotations: the mean of R is zero (no preferred direction).
  Mat3 mean = Mat3::Zero();
  for (int i = 0; i < 20000; ++i) mean += r.rotation().toRotationMatrix();
  EXPECT_LT((mean / 20000).cwiseAbs().maxCoeff(), 0.02);
}

TEST(Pose, So3ExpAndLogAreInverse) {
  Rng rng(3, {0});
  for (int i = 0; i < 1000; ++i) {
    const Vec3 w = rng.direction() * rng.uniform(0.0, 3.1);
    const Mat3 R = so3_exp(w);
    EXPECT_LT(orthonormality_error(R), 1e-12);
    EXPECT_LT((so3_log(R) - w).norm(), 1e-9);
  }
  std::array<double, 16> bad{};
  EXPECT_NE(rigid_transform_problem(bad), "");
  const auto good = to_row_major(Pose::Identity());
  EXPECT_EQ(rigid_transform_problem(good), "");
}

TEST(H5, DatasetsStringsAndAttributesRoundTrip) {
  const testing::TempDir dir;
  const auto path = dir / "test.h5";
  {
    h5::File file = h5::File::create(path);
    const auto g = h5::group(file.root(), "a/b");
    const std::vector<double> values{1, 2, 3, 4, 5, 6};
    h5::write<double>(g, "values", values, {2, 3});
    h5::write_strings(g, "names", {"mug", "", "hammer"});
    h5::set_attr(file.root(), "config", std::string("x: 1\n"));
    h5::set_attr(file.root(), "count", std::int64_t{12});
    file.close();
  }
  const h5::File file = h5::File::open_read(path);
  std::vector<hsize_t> shape;
  const auto g = h5::group(file.root(), "a/b");
  EXPECT_EQ(h5::read<double>(g, "values", &shape), (std::vector<double>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(shape, (std::vector<hsize_t>{2, 3}));
  EXPECT_EQ(h5::read_strings(g, "names"), (std::vector<std::string>{"mug", "", "hammer"}));
  EXPECT_EQ(h5::attr_string(file.root(), "config"), "x: 1\n");
  EXPECT_EQ(h5::attr_int(file.root(), "count"), 12);
  // Named by their path from the file's root, as h5dump shows them.
  EXPECT_THROW_MESSAGE(h5::read<double>(g, "missing"), path.string(),
                       "missing dataset 'a/b/missing'");
  EXPECT_THROW_MESSAGE(h5::read<std::int64_t>(g, "values"), path.string(), "dataset 'a/b/values'",
                       "holds floating-point values", "expected integer");
}

}  // namespace
}  // namespace graspflow
