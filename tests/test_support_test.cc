// The test helpers' own checks: each passes on what it claims and fails, saying why, on what it
// does not, so that a test written with them can fail.
#include "test_support.h"

#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "graspflow/core/error.h"

namespace graspflow {
namespace {

void throw_error(const std::string& message) { throw Error(message); }
void throw_other() { throw std::runtime_error("not a graspflow error"); }
void no_throw() {}

TEST(TestSupport, ContainsPassesOnAPartAndFailsNamingTextAndPart) {
  const std::string text = "shard-00001.h5: belongs to another dataset";
  EXPECT_CONTAINS(text, "another dataset");
  EXPECT_CONTAINS(text, ':');
  EXPECT_CONTAINS(text, "");
  EXPECT_NOT_CONTAINS(text, "shard-00000.h5");
  EXPECT_NONFATAL_FAILURE(EXPECT_CONTAINS(text, "shard-00000.h5"),
                          "text: \"shard-00001.h5: belongs to another dataset\"");
  EXPECT_NONFATAL_FAILURE(EXPECT_CONTAINS(text, "shard-00000.h5"), "part: \"shard-00000.h5\"");
  EXPECT_NONFATAL_FAILURE(EXPECT_CONTAINS(text, '#'), "part: \"#\"");
  EXPECT_NONFATAL_FAILURE(EXPECT_NOT_CONTAINS(text, "another"),
                          "contains \"another\" at offset 27");
  EXPECT_FATAL_FAILURE(ASSERT_CONTAINS(std::string("abc"), "abd"), "does not contain");
  EXPECT_FATAL_FAILURE(ASSERT_NOT_CONTAINS(std::string("abc"), "bc"), "contains");
}

TEST(TestSupport, ThrowMessageNeedsAGraspflowErrorWithEveryPart) {
  EXPECT_THROW_MESSAGE(throw_error("a.h5: row 1: NaN"), "a.h5", "row 1", "NaN");
  ASSERT_THROW_MESSAGE(throw_error("a.h5: row 1: NaN"), std::string("row ") + "1");
  // A part missing from the message, nothing thrown: failures that say so.
  EXPECT_NONFATAL_FAILURE(EXPECT_THROW_MESSAGE(throw_error("a.h5: row 1: NaN"), "a.h5", "row 2"),
                          "part: \"row 2\"");
  EXPECT_NONFATAL_FAILURE(EXPECT_THROW_MESSAGE(no_throw(), "a.h5"),
                          "expected a graspflow::Error from: no_throw()");
  EXPECT_FATAL_FAILURE(ASSERT_THROW_MESSAGE(no_throw(), "a.h5"), "expected a graspflow::Error");
  EXPECT_FATAL_FAILURE(ASSERT_THROW_MESSAGE(throw_error("a.h5"), "b.h5"), "part: \"b.h5\"");
  // Another exception type is not taken for the error: it escapes.
  EXPECT_THROW(EXPECT_THROW_MESSAGE(throw_other(), "not a graspflow error"), std::runtime_error);
}

TEST(TestSupport, ErrorOfGivesTheMessageOrNothing) {
  EXPECT_EQ(testing::error_of([] { throw_error("bad.yaml:3: count"); }), "bad.yaml:3: count");
  EXPECT_EQ(testing::error_of(no_throw), "");
}

TEST(TestSupport, TempDirIsAFreshFolderRemovedWithEverythingInIt) {
  std::filesystem::path kept;
  {
    const testing::TempDir one, two;
    ASSERT_TRUE(std::filesystem::is_directory(one.path()));
    EXPECT_TRUE(std::filesystem::is_empty(one.path()));
    EXPECT_NE(one.path(), two.path());
    std::filesystem::create_directories(one / "a" / "b");
    std::ofstream(one / "a" / "b" / "c.txt") << "c";
    EXPECT_EQ(testing::read_bytes(one.path() / "a" / "b" / "c.txt"), "c");
    kept = one.path();
  }
  EXPECT_FALSE(std::filesystem::exists(kept));
}

}  // namespace
}  // namespace graspflow
