// A fixture with a fresh temporary folder per test (removed after it) and a helper that writes
// synthetic views into it as PNG files.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "convexstitch/io/image.h"
#include "convexstitch/io/image_io.h"

namespace convexstitch::test {

class TempDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           ("convexstitch_" + std::string(info->test_suite_name()) + "_" +
            std::to_string(::getpid()) + "_" + info->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // dir_/view<i>.png for each view, in order.
  std::vector<std::string> WriteViews(const std::vector<Image>& views) {
    std::vector<std::string> paths;
    for (size_t i = 0; i < views.size(); ++i) {
      const std::string path = (dir_ / ("view" + std::to_string(i) + ".png")).string();
      EXPECT_TRUE(SaveImage(path, views[i]).ok());
      paths.push_back(path);
    }
    return paths;
  }

  std::filesystem::path dir_;
};

}  // namespace convexstitch::test
