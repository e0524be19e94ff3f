#include "convexstitch/features/features.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

namespace convexstitch {
namespace {

// Gray [0, 1] float -> 8-bit with rounding; NaN becomes 0 (std::clamp would keep it).
cv::Mat ToGray8(const Image& image) {
  const Image gray = ToGray(image);
  cv::Mat gray8(gray.height_px, gray.width_px, CV_8UC1);
  uchar* out = gray8.ptr<uchar>();  // Freshly allocated, hence continuous.
  for (std::size_t i = 0; i < gray.pixels.size(); ++i) {
    const float v = gray.pixels[i];
    const float clamped = v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f;
    out[i] = static_cast<uchar>(clamped * 255.0f + 0.5f);
  }
  return gray8;
}

// Total order used to rank keypoints: strongest first, then position and the remaining
// fields, and finally the descriptor bytes, so that the order never depends on the order in
// which OpenCV's parallel workers reported the keypoints.
struct KeypointRank {
  const std::vector<cv::KeyPoint>& keypoints;
  const cv::Mat& descriptors;

  bool operator()(int i, int j) const {
    const cv::KeyPoint& a = keypoints[static_cast<std::size_t>(i)];
    const cv::KeyPoint& b = keypoints[static_cast<std::size_t>(j)];
    if (a.response != b.response) return a.response > b.response;
    if (a.pt.x != b.pt.x) return a.pt.x < b.pt.x;
    if (a.pt.y != b.pt.y) return a.pt.y < b.pt.y;
    if (a.size != b.size) return a.size < b.size;
    if (a.angle != b.angle) return a.angle < b.angle;
    if (a.octave != b.octave) return a.octave < b.octave;
    const float* da = descriptors.ptr<float>(i);
    const float* db = descriptors.ptr<float>(j);
    return std::lexicographical_compare(da, da + descriptors.cols, db, db + descriptors.cols);
  }
};

DetectFeaturesResult DetectFailure(Status status, std::string message) {
  DetectFeaturesResult result;
  result.status = status;
  result.message = std::move(message);
  return result;
}

cv::Mat DescriptorMat(const ImageFeatures& features) {
  // Wraps without copying; OpenCV only reads it.
  return cv::Mat(features.size(), features.descriptor_size, CV_32F,
                 const_cast<float*>(features.descriptors.data()));
}

}  // namespace

bool FeatureOptions::Validate(std::string* why) const {
  std::string problem;
  if (max_features < 1) {
    problem = "max_features must be >= 1, got " + std::to_string(max_features);
  } else if (num_octave_layers < 1) {
    problem = "num_octave_layers must be >= 1, got " + std::to_string(num_octave_layers);
  } else if (!(contrast_threshold >= 0.0) || !std::isfinite(contrast_threshold)) {
    problem =
        "contrast_threshold must be finite and >= 0, got " + std::to_string(contrast_threshold);
  } else if (!(edge_threshold > 0.0) || !std::isfinite(edge_threshold)) {
    problem = "edge_threshold must be finite and > 0, got " + std::to_string(edge_threshold);
  } else if (!(sigma > 0.0) || !std::isfinite(sigma)) {
    problem = "sigma must be finite and > 0, got " + std::to_string(sigma);
  }
  if (why != nullptr) *why = problem;
  return problem.empty();
}

bool MatchOptions::Validate(std::string* why) const {
  std::string problem;
  if (!(ratio > 0.0 && ratio <= 1.0)) {
    problem = "ratio must be in (0, 1], got " + std::to_string(ratio);
  }
  if (why != nullptr) *why = problem;
  return problem.empty();
}

bool ImageFeatures::IsConsistent() const {
  const std::size_t n = keypoints_px.size();
  return descriptor_size >= 1 && sizes_px.size() == n && orientations_deg.size() == n &&
         responses.size() == n &&
         descriptors.size() == n * static_cast<std::size_t>(descriptor_size);
}

DetectFeaturesResult DetectFeatures(const Image& image, const FeatureOptions& options) {
  std::string why;
  if (!options.Validate(&why)) return DetectFailure(Status::kInvalidOptions, why);
  if (!image.IsConsistent() || image.empty()) {
    return DetectFailure(Status::kInvalidInput,
                         "DetectFeatures needs a non-empty image whose pixel buffer matches its "
                         "shape");
  }

  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  try {
    const cv::Mat gray8 = ToGray8(image);
    // nfeatures = 0: no cap inside OpenCV. Its cap (KeyPointsFilter::retainBest) uses
    // nth_element on keypoints gathered in thread-scheduling order, so ties at the cut-off
    // would make the kept set depend on cv::getNumThreads(). We rank and cap below instead.
    cv::Ptr<cv::SIFT> sift =
        cv::SIFT::create(0, options.num_octave_layers, options.contrast_threshold,
                         options.edge_threshold, options.sigma);
    sift->detectAndCompute(gray8, cv::noArray(), keypoints, descriptors);
  } catch (const cv::Exception& e) {
    return DetectFailure(Status::kInvalidInput, std::string("OpenCV SIFT failed: ") + e.what());
  }
  if (!keypoints.empty() &&
      (descriptors.rows != static_cast<int>(keypoints.size()) || descriptors.type() != CV_32F)) {
    return DetectFailure(Status::kInvalidInput,
                         "OpenCV SIFT returned " + std::to_string(descriptors.rows) +
                             " descriptors for " + std::to_string(keypoints.size()) + " keypoints");
  }

  std::vector<int> order(keypoints.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), KeypointRank{keypoints, descriptors});
  const std::size_t kept = std::min(order.size(), static_cast<std::size_t>(options.max_features));

  DetectFeaturesResult result;
  result.num_detected = static_cast<int>(keypoints.size());
  ImageFeatures& features = result.features;
  features.image_width_px = image.width_px;
  features.image_height_px = image.height_px;
  features.descriptor_size = keypoints.empty() ? 128 : descriptors.cols;
  features.keypoints_px.reserve(kept);
  features.sizes_px.reserve(kept);
  features.orientations_deg.reserve(kept);
  features.responses.reserve(kept);
  features.descriptors.reserve(kept * static_cast<std::size_t>(features.descriptor_size));
  for (std::size_t k = 0; k < kept; ++k) {
    const int i = order[k];
    const cv::KeyPoint& kp = keypoints[static_cast<std::size_t>(i)];
    features.keypoints_px.emplace_back(kp.pt.x, kp.pt.y);
    features.sizes_px.push_back(kp.size);
    features.orientations_deg.push_back(kp.angle);
    features.responses.push_back(kp.response);
    const float* row = descriptors.ptr<float>(i);
    features.descriptors.insert(features.descriptors.end(), row, row + descriptors.cols);
  }
  result.status = Status::kOk;
  result.message = "ok";
  return result;
}

std::vector<FeatureMatch> MatchFeatures(const ImageFeatures& features1,
                                        const ImageFeatures& features2,
                                        const MatchOptions& options) {
  std::string why;
  CONVEXSTITCH_CHECK(options.Validate(&why), why);
  CONVEXSTITCH_CHECK(features1.IsConsistent() && features2.IsConsistent(),
                     "inconsistent ImageFeatures");
  CONVEXSTITCH_CHECK(features1.descriptor_size == features2.descriptor_size,
                     "descriptor sizes differ (" + std::to_string(features1.descriptor_size) +
                         " vs " + std::to_string(features2.descriptor_size) + ")");
  std::vector<FeatureMatch> matches;
  if (features1.size() == 0 || features2.size() < 2) return matches;

  const cv::Mat descriptors1 = DescriptorMat(features1);
  const cv::Mat descriptors2 = DescriptorMat(features2);
  // Exhaustive search: exact and deterministic (each query row is computed independently, so
  // OpenCV's row-parallel loop does not change the result).
  const cv::BFMatcher matcher(cv::NORM_L2, /*crossCheck=*/false);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(descriptors1, descriptors2, knn, 2);
  std::vector<cv::DMatch> reverse;
  if (options.mutual) matcher.match(descriptors2, descriptors1, reverse);

  const float ratio = static_cast<float>(options.ratio);
  for (const std::vector<cv::DMatch>& candidates : knn) {
    if (candidates.size() < 2) continue;
    const cv::DMatch& best = candidates[0];
    // Strict: equal distances (an ambiguous pair) never pass, whatever the ratio.
    if (!(best.distance < ratio * candidates[1].distance)) continue;
    if (options.mutual &&
        reverse[static_cast<std::size_t>(best.trainIdx)].trainIdx != best.queryIdx) {
      continue;
    }
    matches.push_back({best.queryIdx, best.trainIdx, best.distance});
  }
  // knnMatch returns one row per query in query order; sort anyway so that the documented
  // order does not rest on that detail.
  std::sort(matches.begin(), matches.end(),
            [](const FeatureMatch& a, const FeatureMatch& b) { return a.index1 < b.index1; });
  return matches;
}

}  // namespace convexstitch
