#include "support/hugin_check.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <sstream>

#include "convexstitch/features/features.h"
#include "convexstitch/io/image_io.h"

namespace convexstitch::test {
namespace {

// The layer's colours where `alpha` (and the other layer's, if given) is full, black elsewhere.
Image MaskedRgb(const Image& layer, const Image* other) {
  Image out = Image::Zeros(layer.width_px, layer.height_px, 3);
  for (int y = 0; y < layer.height_px; ++y) {
    for (int x = 0; x < layer.width_px; ++x) {
      const bool in = layer.at(x, y, 3) > 0.99f && (!other || other->at(x, y, 3) > 0.99f);
      for (int c = 0; c < 3; ++c) out.at(x, y, c) = in ? layer.at(x, y, c) : 0.0f;
    }
  }
  return out;
}

std::string Quote(const std::string& s) {
  std::string quoted = "'";
  for (const char c : s) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

}  // namespace

bool NonaAvailable() { return std::system("command -v nona > /dev/null 2>&1") == 0; }

std::vector<std::map<char, double>> ParsePtoLineFields(const std::string& pto, char kind) {
  std::vector<std::map<char, double>> result;
  std::istringstream lines(pto);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.size() < 2 || line[0] != kind || line[1] != ' ') continue;
    std::map<char, double>& fields = result.emplace_back();
    std::istringstream words(line.substr(2));
    std::string f;
    while (words >> f) {
      if (f.size() < 2) continue;
      const bool number = std::isdigit(static_cast<unsigned char>(f[1])) || f[1] == '-';
      if (number) fields[f[0]] = std::stod(f.substr(1));
    }
  }
  return result;
}

std::vector<HuginAngles> ParseImageAngles(const std::string& pto) {
  std::vector<HuginAngles> angles;
  for (std::map<char, double>& f : ParsePtoLineFields(pto, 'i')) {
    angles.push_back({.yaw_deg = f['y'], .pitch_deg = f['p'], .roll_deg = f['r']});
  }
  return angles;
}

std::vector<Image> RenderWithNona(const std::filesystem::path& pto,
                                  const std::string& prefix,
                                  int num_images) {
  const std::string command =
      "nona -m TIFF_m -o " + Quote(prefix) + " " + Quote(pto.string()) + " > /dev/null 2>&1";
  EXPECT_EQ(std::system(command.c_str()), 0) << command;
  std::vector<Image> layers;
  for (int k = 0; k < num_images; ++k) {
    char suffix[16];
    std::snprintf(suffix, sizeof(suffix), "%04d.tif", k);
    const LoadImageResult loaded = LoadImage(prefix + suffix);
    EXPECT_TRUE(loaded.ok()) << loaded.message;
    if (!loaded.ok() || loaded.image.channels != 4) return {};
    layers.push_back(loaded.image);
  }
  return layers;
}

double MedianFeatureOffsetPx(const Image& a, const Image& b, bool common_alpha) {
  const DetectFeaturesResult fa = DetectFeatures(MaskedRgb(a, common_alpha ? &b : nullptr));
  const DetectFeaturesResult fb = DetectFeatures(MaskedRgb(b, common_alpha ? &a : nullptr));
  if (!fa.ok() || !fb.ok()) return -1.0;
  MatchOptions mutual;
  mutual.mutual = true;
  const std::vector<FeatureMatch> matches = MatchFeatures(fa.features, fb.features, mutual);
  std::vector<double> offsets;
  for (const FeatureMatch& m : matches) {
    offsets.push_back(
        (fa.features.keypoints_px[m.index1] - fb.features.keypoints_px[m.index2]).norm());
  }
  if (offsets.size() < 10) return -1.0;
  std::nth_element(offsets.begin(), offsets.begin() + offsets.size() / 2, offsets.end());
  return offsets[offsets.size() / 2];
}

double AngleDeg(const Eigen::Matrix3d& R) {
  return Eigen::AngleAxisd(R).angle() * 180.0 / std::numbers::pi;
}

double MaxRelativeRotationErrorDeg(const std::vector<HuginAngles>& angles,
                                   const std::vector<Eigen::Matrix3d>& R_camera_from_world) {
  EXPECT_EQ(angles.size(), R_camera_from_world.size());
  double max_error_deg = 0.0;
  for (std::size_t i = 0; i < angles.size() && i < R_camera_from_world.size(); ++i) {
    for (std::size_t j = i + 1; j < angles.size() && j < R_camera_from_world.size(); ++j) {
      const Eigen::Matrix3d rel =
          RotationFromHuginAngles(angles[j]) * RotationFromHuginAngles(angles[i]).transpose();
      const Eigen::Matrix3d rel_truth = R_camera_from_world[j] * R_camera_from_world[i].transpose();
      max_error_deg = std::max(max_error_deg, AngleDeg(rel * rel_truth.transpose()));
    }
  }
  return max_error_deg;
}

void ExpectNeighbouringLayersAgree(const std::vector<Image>& layers, double max_offset_px) {
  for (std::size_t i = 0; i + 1 < layers.size(); ++i) {
    const double offset = MedianFeatureOffsetPx(layers[i], layers[i + 1], true);
    EXPECT_GE(offset, 0.0) << "too few matches between layers " << i << " and " << i + 1;
    EXPECT_LT(offset, max_offset_px) << "layers " << i << ", " << i + 1;
  }
}

}  // namespace convexstitch::test
