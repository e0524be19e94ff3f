#include "convexstitch/core/version.h"

#include <gtest/gtest.h>

#include <regex>
#include <string>

namespace convexstitch {
namespace {

TEST(Version, IsSemanticAndFullVersionAddsTheGitDescription) {
  const std::string version(VersionString());
  EXPECT_TRUE(std::regex_match(version, std::regex(R"(\d+\.\d+\.\d+)"))) << version;
  const std::string git(GitDescribe());
  EXPECT_EQ(FullVersion(), git.empty() ? version : version + " (" + git + ")");
  EXPECT_EQ(git.find('\n'), std::string::npos) << git;
}

}  // namespace
}  // namespace convexstitch
