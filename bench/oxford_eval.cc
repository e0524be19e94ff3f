// Robust homography estimation on real image pairs with ground truth: the Oxford affine
// sequences (Mikolajczyk et al.), pairs img1 -> imgN, N = 2..6, following the real-data
// protocol of Nakano, CVPR 2023, Sec. 6.2 (there on HPatches):
//   - SIFT (OpenCV, cv::SIFT::create() defaults) on grayscale images, the 8000 strongest
//     keypoints per image at most; matched ONCE per pair (brute-force L2 2-NN, Lowe ratio 0.8);
//   - ground-truth inliers: matches whose forward transfer error under H_gt is < 5 px;
//   - every method runs on exactly the same matches (features are computed once, cached in
//     memory).
// Per method: mean / median NSPT (Sec. 6), mean / median corner error of the image-1 frame
// corners (0,0), (w,0), (w,h), (0,h) and the fraction of pairs below 1 / 3 / 5 px, inlier F1
// against the ground-truth inliers, the estimation time per pair (steady_clock around the
// estimator call only), failures (no H / status not ok) and implausible outputs (the returned
// H does not map the image-1 frame to a convex polygon with the same orientation, or violates
// cheirality over it). Randomized methods run over K seeds and report means over the seeds;
// OpenCV's methods have no seed control (fixed internal seed) and deterministic methods run once.
//
// Failures count as NSPT = 1 and as a corner error equal to the image-2 diagonal (the same cap
// NSPT uses); corner errors are capped there too (a corner sent to infinity is capped).
//
// Usage: bench_oxford DATASET_DIR [--seeds K] [--csv PATH] [--pairs-csv PATH]
//                     [--markdown PATH] [--methods LIST]
// LIST: comma-separated method names or groups ("all", "ours", "opencv"); see --help.
//
// Image data is only READ from DATASET_DIR (licence: research data, see
// shared/data/oxford-affine/SOURCE.md); nothing is copied.
#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "convexstitch/core/rng.h"
#include "convexstitch/estimation/metrics.h"
#include "convexstitch/geometry/checks.h"
#include "convexstitch/geometry/homography.h"
#include "convexstitch/io/image.h"
#include "convexstitch/io/image_io.h"
#include "support/synthetic_scene.h"

// Build with -DCONVEXSTITCH_BENCH_OXFORD_OPENCV_ONLY to compile only the OpenCV baselines (for
// trees in which the robust estimators are not implemented yet).
#ifndef CONVEXSTITCH_BENCH_OXFORD_OPENCV_ONLY
#include "convexstitch/estimation/estimate_homography.h"
#include "convexstitch/estimation/lo_ransac.h"
#include "convexstitch/estimation/solvers/dlt.h"
#include "convexstitch/geometry/ellipse_fit.h"
#endif

namespace convexstitch {
namespace {

namespace fs = std::filesystem;

constexpr int kMaxKeypoints = 8000;           // Strongest SIFT keypoints kept per image.
constexpr double kLoweRatio = 0.8;            // Sec. 6.2 protocol of this benchmark.
constexpr double kGtInlierThresholdPx = 5.0;  // Sec. 6.2: ground-truth inliers.

// ---------------------------------------------------------------------------------------------
// Command line.

struct Flags {
  std::string dataset_dir;
  int seeds = 10;
  std::string csv_path;
  std::string pairs_csv_path;
  std::string markdown_path;
  std::string methods = "all";
  int time_repeats = 1;
  int min_gt_inliers = 10;
  int low_inlier_trials = 0;  // > 0: run the low-inlier study instead (trials per phi).
};

[[noreturn]] void Usage(const char* argv0, const std::string& method_names) {
  std::fprintf(stderr,
               "usage: %s DATASET_DIR [--seeds K] [--csv PATH] [--pairs-csv PATH] "
               "[--markdown PATH] [--methods LIST]\n"
               "  DATASET_DIR  folder with one sub-folder per sequence (img1.* .. img6.*, "
               "H1to2p .. H1to6p)\n"
               "  --seeds K    seeds per randomized method (default 10)\n"
               "  --csv PATH   summary table as CSV (one row per method)\n"
               "  --pairs-csv PATH  one row per (method, pair, seed)\n"
               "  --markdown PATH   the printed Markdown tables, also written to a file\n"
               "  --time-repeats R  call each estimator R times per (pair, seed) and keep the\n"
               "                    fastest call's time (the output is identical; default 1)\n"
               "  --min-gt-inliers N  second table over the pairs with >= N GT inliers "
               "(default 10)\n"
               "  --low-inlier T    instead: the low-inlier study (30/10/5/2%% inliers; Oxford\n"
               "                    pairs + outliers, and T synthetic Fig. 5 scenes per phi)\n"
               "  --methods LIST    comma-separated; groups all, ours, opencv, ablation, extra;\n"
               "                    methods:\n    %s\n",
               argv0, method_names.c_str());
  std::exit(2);
}

// ---------------------------------------------------------------------------------------------
// Data: sequences, pairs, SIFT matches.

struct SiftFeatures {
  ImageSize size;
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
};

struct PairData {
  std::string sequence;
  int index = 0;  // N of img1 -> imgN.
  ImageSize image1, image2;
  Eigen::Matrix3d H_gt = Eigen::Matrix3d::Identity();
  Points2 src, dst;                         // The tentative matches.
  std::vector<cv::Point2f> src_cv, dst_cv;  // The same, for OpenCV (converted once).
  std::vector<char> gt_inlier;              // Forward error under H_gt < 5 px.
  int num_gt_inliers = 0;
  // Per match: Lowe's distance ratio d1 / d2 (lower = more distinctive), or a synthesized
  // score of the same kind in the low-inlier study.
  std::vector<double> quality;
  std::string Name() const { return sequence + " 1-" + std::to_string(index); }
};

std::string FindImage(const fs::path& dir, int index) {
  static const char* kExtensions[] = {".png", ".ppm", ".pgm", ".jpg", ".jpeg", ".tif", ".bmp"};
  for (const char* ext : kExtensions) {
    const fs::path p = dir / ("img" + std::to_string(index) + ext);
    if (fs::is_regular_file(p)) return p.string();
  }
  return {};
}

bool ReadMatrix3(const fs::path& path, Eigen::Matrix3d* H) {
  std::ifstream in(path);
  if (!in) return false;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      if (!(in >> (*H)(r, c))) return false;
    }
  }
  return H->allFinite();
}

// Images are read with the library's LoadImage (OpenImageIO) and converted with ToGray (Rec. 601
// luma), then quantised to 8 bits for OpenCV's SIFT (the same path as DetectFeatures).
cv::Mat LoadGray8(const std::string& path) {
  const LoadImageResult loaded = LoadImage(path);
  if (!loaded.ok()) {
    std::fprintf(stderr, "%s\n", loaded.message.c_str());
    return {};
  }
  const Image gray = ToGray(loaded.image);
  cv::Mat out(gray.height_px, gray.width_px, CV_8U);
  for (int y = 0; y < gray.height_px; ++y) {
    for (int x = 0; x < gray.width_px; ++x) {
      const float v = std::clamp(gray.at(x, y), 0.0f, 1.0f);
      out.at<uchar>(y, x) = static_cast<uchar>(std::lround(v * 255.0f));
    }
  }
  return out;
}

bool ComputeFeatures(const std::string& path,
                     const cv::Ptr<cv::SIFT>& sift,
                     SiftFeatures* features) {
  const cv::Mat gray = LoadGray8(path);
  if (gray.empty()) return false;
  features->size = ImageSize{gray.cols, gray.rows};
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  sift->detectAndCompute(gray, cv::noArray(), keypoints, descriptors);
  if (static_cast<int>(keypoints.size()) > kMaxKeypoints) {
    std::vector<int> order(keypoints.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return keypoints[a].response > keypoints[b].response; });
    order.resize(kMaxKeypoints);
    std::sort(order.begin(), order.end());  // Keep the detector's order among the survivors.
    std::vector<cv::KeyPoint> kept;
    cv::Mat kept_descriptors(kMaxKeypoints, descriptors.cols, descriptors.type());
    for (int i = 0; i < kMaxKeypoints; ++i) {
      kept.push_back(keypoints[order[i]]);
      descriptors.row(order[i]).copyTo(kept_descriptors.row(i));
    }
    keypoints = std::move(kept);
    descriptors = kept_descriptors;
  }
  features->keypoints = std::move(keypoints);
  features->descriptors = descriptors;
  return true;
}

void MatchPair(const SiftFeatures& f1, const SiftFeatures& f2, PairData* pair) {
  cv::BFMatcher matcher(cv::NORM_L2);
  std::vector<std::vector<cv::DMatch>> knn;
  if (!f1.descriptors.empty() && !f2.descriptors.empty()) {
    matcher.knnMatch(f1.descriptors, f2.descriptors, knn, 2);
  }
  for (const auto& m : knn) {
    if (m.size() < 2 || !(m[0].distance < kLoweRatio * m[1].distance)) continue;
    const cv::Point2f& a = f1.keypoints[m[0].queryIdx].pt;
    const cv::Point2f& b = f2.keypoints[m[0].trainIdx].pt;
    pair->src.emplace_back(a.x, a.y);
    pair->dst.emplace_back(b.x, b.y);
    pair->src_cv.push_back(a);
    pair->dst_cv.push_back(b);
    pair->quality.push_back(m[1].distance > 0.0f ? m[0].distance / m[1].distance : 1.0);
  }
  const std::vector<double> errors = ForwardTransferErrors(pair->H_gt, pair->src, pair->dst);
  pair->gt_inlier.resize(errors.size());
  pair->num_gt_inliers = 0;
  for (size_t i = 0; i < errors.size(); ++i) {
    pair->gt_inlier[i] = errors[i] < kGtInlierThresholdPx ? 1 : 0;
    pair->num_gt_inliers += pair->gt_inlier[i];
  }
}

std::vector<PairData> LoadDataset(const std::string& dir, double* feature_seconds) {
  std::vector<fs::path> sequences;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.is_directory()) sequences.push_back(entry.path());
  }
  std::sort(sequences.begin(), sequences.end());
  const cv::Ptr<cv::SIFT> sift = cv::SIFT::create();
  std::vector<PairData> pairs;
  const auto t0 = std::chrono::steady_clock::now();
  for (const fs::path& seq : sequences) {
    const std::string img1 = FindImage(seq, 1);
    if (img1.empty()) continue;
    std::vector<int> indices;
    for (int n = 2; n <= 6; ++n) {
      if (!FindImage(seq, n).empty() &&
          fs::is_regular_file(seq / ("H1to" + std::to_string(n) + "p")))
        indices.push_back(n);
    }
    if (indices.empty()) continue;
    SiftFeatures f1;
    if (!ComputeFeatures(img1, sift, &f1)) {
      std::fprintf(stderr, "cannot read %s, skipping the sequence\n", img1.c_str());
      continue;
    }
    for (int n : indices) {
      PairData pair;
      pair.sequence = seq.filename().string();
      pair.index = n;
      if (!ReadMatrix3(seq / ("H1to" + std::to_string(n) + "p"), &pair.H_gt)) {
        std::fprintf(stderr, "cannot parse %s/H1to%dp, skipping\n", seq.c_str(), n);
        continue;
      }
      SiftFeatures fn;
      if (!ComputeFeatures(FindImage(seq, n), sift, &fn)) {
        std::fprintf(stderr, "cannot read %s img%d, skipping\n", seq.c_str(), n);
        continue;
      }
      pair.image1 = f1.size;
      pair.image2 = fn.size;
      MatchPair(f1, fn, &pair);
      std::fprintf(stderr, "  %-10s kp %5zu / %5zu  matches %5zu  gt inliers %5d (%.1f%%)\n",
                   pair.Name().c_str(), f1.keypoints.size(), fn.keypoints.size(), pair.src.size(),
                   pair.num_gt_inliers,
                   pair.src.empty()
                       ? 0.0
                       : 100.0 * pair.num_gt_inliers / static_cast<double>(pair.src.size()));
      pairs.push_back(std::move(pair));
    }
  }
  *feature_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return pairs;
}

// ---------------------------------------------------------------------------------------------
// Methods.

struct Outcome {
  bool ok = false;
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();
  std::vector<char> mask;  // One entry per match; empty = none reported.
  std::string status = "not_run";
  bool guard_rejected = false;  // Ours: status kImplausibleWarp.
};

struct Method {
  std::string name;
  std::string group;  // "ours" or "opencv".
  bool randomized = false;
  std::function<Outcome(const PairData&, std::uint64_t seed)> run;
};

Outcome RunOpenCv(
    const PairData& pair, int method, double threshold, int max_iters, double confidence) {
  Outcome out;
  cv::Mat mask;
  cv::Mat H;
  try {
    H = cv::findHomography(pair.src_cv, pair.dst_cv, method, threshold, mask, max_iters,
                           confidence);
  } catch (const cv::Exception& e) {
    out.status = "exception";
    return out;
  }
  if (H.empty() || H.rows != 3 || H.cols != 3) {
    out.status = "empty";
    return out;
  }
  cv::Mat Hd;
  H.convertTo(Hd, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out.H(r, c) = Hd.at<double>(r, c);
  if (!out.H.allFinite()) {
    out.status = "non_finite";
    return out;
  }
  out.ok = true;
  out.status = "ok";
  if (!mask.empty()) {
    out.mask.resize(pair.src.size());
    const cv::Mat m = mask.reshape(1, static_cast<int>(mask.total()));
    for (size_t i = 0; i < out.mask.size() && i < m.total(); ++i)
      out.mask[i] = m.at<uchar>(static_cast<int>(i)) != 0 ? 1 : 0;
  }
  return out;
}

#ifndef CONVEXSTITCH_BENCH_OXFORD_OPENCV_ONLY
Outcome RunOurs(const PairData& pair,
                HomographyEstimationOptions options,
                bool set_image1,
                std::uint64_t seed,
                bool use_quality = false) {
  options.lo_ransac.seed = seed;
  if (set_image1) options.image1 = pair.image1;
  Outcome out;
  RobustHomographyResult result;
  try {
    result = EstimateHomography(
        pair.src, pair.dst, options,
        use_quality ? std::span<const double>(pair.quality) : std::span<const double>());
  } catch (const std::exception& e) {
    out.status = std::string("exception: ") + e.what();
    return out;
  }
  out.status = std::string(StatusToString(result.status));
  out.guard_rejected = result.status == Status::kImplausibleWarp;
  if (!result.ok() || !result.H_dst_from_src.allFinite()) return out;
  out.ok = true;
  out.H = result.H_dst_from_src;
  out.mask = result.inlier_mask;
  return out;
}
// The oracle of the low-inlier study (group "extra"): the gold-standard fit on exactly the
// pair's ground-truth inliers (forward error < 5 px under H_gt): the DLT on them, then
// Levenberg-Marquardt on the forward (`symmetric` = false, Eq. 4) or symmetric transfer error.
// No outlier is seen, so its corner error is what the instance allows a fit on its inliers; a
// robust estimator that recovers exactly these inliers ends there.
Outcome RunOracle(const PairData& pair, bool symmetric, bool consensus = false) {
  Outcome out;
  Points2 src, dst;
  for (size_t i = 0; i < pair.src.size(); ++i) {
    if (!pair.gt_inlier[i]) continue;
    src.push_back(pair.src[i]);
    dst.push_back(pair.dst[i]);
  }
  const HomographySolverResult dlt = SolveHomographyDlt(src, dst);
  if (!dlt.ok()) {
    out.status = std::string(StatusToString(dlt.status));
    return out;
  }
  RefineOptions refine;
  refine.symmetric = symmetric;
  const RefineResult lm = RefineHomography(src, dst, {}, dlt.H_dst_from_src, refine);
  out.ok = true;
  out.status = "ok";
  out.H = lm.ok() ? lm.H_dst_from_src : dlt.H_dst_from_src;
  out.mask = pair.gt_inlier;
  if (consensus) {
    // The label-blind ceiling: from the GT-inlier fit, re-select every match within 5 px of
    // the current model (GT inliers and the near-inliers that a 5 px consensus cannot tell
    // apart) and refit, until the set is stable (at most 10 rounds).
    for (int round = 0; round < 10; ++round) {
      std::vector<char> mask(pair.src.size(), 0);
      std::vector<double> weights(pair.src.size(), 0.0);
      for (size_t i = 0; i < pair.src.size(); ++i) {
        mask[i] = ForwardTransferError(out.H, pair.src[i], pair.dst[i]) <= kGtInlierThresholdPx;
        weights[i] = mask[i] ? 1.0 : 0.0;
      }
      const bool stable = mask == out.mask;
      out.mask = mask;
      if (stable) break;
      const RefineResult again = RefineHomography(pair.src, pair.dst, weights, out.H, refine);
      if (!again.ok()) break;
      out.H = again.H_dst_from_src;
    }
  }
  return out;
}

#endif

std::vector<Method> AllMethods() {
  std::vector<Method> methods;
#ifndef CONVEXSTITCH_BENCH_OXFORD_OPENCV_ONLY
  const auto ours = [&](std::string name, HomographyEstimationOptions options, bool randomized,
                        bool set_image1) {
    methods.push_back(Method{std::move(name), "ours", randomized,
                             [options, set_image1](const PairData& p, std::uint64_t seed) {
                               return RunOurs(p, options, set_image1, seed);
                             }});
  };
  {
    HomographyEstimationOptions o;  // Product defaults, with the image-1 frame for the guard.
    ours("ours-default", o, o.seed_gnc_with_lo_ransac || o.method == RobustMethod::kLoRansac, true);
    // Diagnostic (group "extra", not in "all"): the default with the seeding LO-RANSAC allowed
    // the full iteration budget of lo_ransac (2500) instead of seed_max_iterations.
    o.seed_max_iterations = o.lo_ransac.max_iterations;
    ours("ours-default-seed" + std::to_string(o.seed_max_iterations), o, true, true);
    methods.back().group = "extra";
  }
  {
    // The product defaults given the matches' quality (Lowe's ratio): PROSAC + SPRT seed.
    const HomographyEstimationOptions o;
    methods.push_back(Method{"ours-quality", "ours", true, [o](const PairData& p, std::uint64_t s) {
                               return RunOurs(p, o, true, s, true);
                             }});
  }
  {
    // Diagnostic (group "extra"): the seeding LO-RANSAC of before issue 17 (the ConvexDLT
    // local solver), without and with the quality.
    HomographyEstimationOptions o;
    o.seed_lo_solver = LinearSolver::kConvexDlt;
    ours("ours-default-seedconvexdlt", o, true, true);
    methods.back().group = "extra";
    methods.push_back(
        Method{"ours-quality-seedconvexdlt", "extra", true,
               [o](const PairData& p, std::uint64_t s) { return RunOurs(p, o, true, s, true); }});
  }
  {
    // Diagnostic (group "extra"): the defaults with the sigma-consensus++ final weighting,
    // without and with the quality.
    HomographyEstimationOptions o;
    o.sigma_consensus = true;
    ours("ours-default-sigma", o, true, true);
    methods.back().group = "extra";
    methods.push_back(
        Method{"ours-quality-sigma", "extra", true,
               [o](const PairData& p, std::uint64_t s) { return RunOurs(p, o, true, s, true); }});
  }
  {
    // Diagnostic (group "extra"): the final refit from the noise scale (refit_*), given the
    // quality (ours-quality-refit-*) and without (ours-default-refit-*); -rK = K rounds, -kX =
    // noise scale X, -mY = minimum threshold Y px, -h/-s/-t = hard / sigma-consensus / Tukey.
    const auto refit = [&](int rounds, double k, double min_px, RefitWeighting weighting,
                           bool gated = false) {
      HomographyEstimationOptions o;
      o.refit_iterations = rounds;
      o.refit_noise_scale = k;
      o.refit_min_threshold_px = min_px;
      o.refit_weighting = weighting;
      o.refit_only_with_excess_tail = gated;
      char name[96];
      std::snprintf(name, sizeof(name), "ours-quality-refit-r%d-k%g-m%g-%s%s", rounds, k, min_px,
                    std::string(RefitWeightingToString(weighting)).substr(0, 1).c_str(),
                    gated ? "-tail" : "");
      methods.push_back(Method{name, "extra", true, [o](const PairData& p, std::uint64_t s) {
                                 return RunOurs(p, o, true, s, true);
                               }});
      std::string uniform = name;
      uniform.replace(0, std::string("ours-quality").size(), "ours-default");
      methods.push_back(Method{uniform, "extra", true, [o](const PairData& p, std::uint64_t s) {
                                 return RunOurs(p, o, true, s, false);
                               }});
    };
    // The variants of docs/benchmarks.md ("final refit"); the default is off (= -r0), the
    // variant that won when on is r1-k3-m3-s.
    refit(0, 3.0, 3.0, RefitWeighting::kSigmaConsensus);  // -r0: off (the default).
    refit(1, 3.0, 3.0, RefitWeighting::kSigmaConsensus);
    refit(2, 3.0, 3.0, RefitWeighting::kSigmaConsensus);
    refit(1, 3.0, 2.0, RefitWeighting::kSigmaConsensus);
    refit(1, 3.0, 5.0, RefitWeighting::kSigmaConsensus);  // Fixed 5 px.
    refit(1, 4.685, 3.0, RefitWeighting::kTukey);
    refit(1, 3.0, 2.0, RefitWeighting::kHard);
    refit(1, 3.0, 3.0, RefitWeighting::kHard);
    refit(1, 3.0, 3.0, RefitWeighting::kSigmaConsensus, true);
    refit(2, 3.0, 3.0, RefitWeighting::kSigmaConsensus, true);
    refit(1, 3.0, 4.0, RefitWeighting::kHard);
    refit(1, 2.5, 3.0, RefitWeighting::kHard);
  }
  {
    // Diagnostic (group "extra"): the PROSAC seed's termination, given the quality; -cX =
    // confidence X, -capN = at most N draws (docs/benchmarks.md, "low inlier ratios").
    const auto seed = [&](double confidence, int cap) {
      HomographyEstimationOptions o;
      o.lo_ransac.prosac.confidence = confidence;
      o.lo_ransac.prosac.max_iterations = cap;
      char name[96];
      std::snprintf(name, sizeof(name), "ours-quality-prosac-c%g-cap%d", confidence, cap);
      methods.push_back(Method{name, "extra", true, [o](const PairData& p, std::uint64_t s) {
                                 return RunOurs(p, o, true, s, true);
                               }});
    };
    seed(0.99999, 50000);
    seed(0.99999, 200000);
    seed(0.999, 200000);
  }
  for (const bool symmetric : {false, true}) {
    methods.push_back(
        Method{symmetric ? "oracle-gt-sym" : "oracle-gt-fwd", "extra", false,
               [symmetric](const PairData& p, std::uint64_t) { return RunOracle(p, symmetric); }});
  }
  methods.push_back(
      Method{"oracle-consensus", "extra", false,
             [](const PairData& p, std::uint64_t) { return RunOracle(p, false, true); }});
  const EllipseFitMethod fits[] = {EllipseFitMethod::kBoundingBox, EllipseFitMethod::kMinRect,
                                   EllipseFitMethod::kMinQuad};
  for (EllipseFitMethod fit : fits) {
    HomographyEstimationOptions o;
    o.method = RobustMethod::kMEstimator;
    o.gnc.solver = LinearSolver::kConvexDlt;
    o.gnc.convex_dlt.fit = fit;
    o.seed_gnc_with_lo_ransac = true;
    ours("mest-convexdlt-" + std::string(EllipseFitMethodToString(fit)), o, true, false);
    if (fit == EllipseFitMethod::kMinRect) {
      o.seed_gnc_with_lo_ransac = false;  // Plain GNC from all matches: deterministic.
      ours("mest-convexdlt-minrect-unseeded", o, false, false);
    }
  }
  {
    HomographyEstimationOptions o;
    o.method = RobustMethod::kMEstimator;
    o.gnc.solver = LinearSolver::kDlt;
    o.seed_gnc_with_lo_ransac = true;
    ours("mest-dlt", o, true, false);
  }
  for (LinearSolver solver : {LinearSolver::kDlt, LinearSolver::kConvexDlt}) {
    for (bool sign : {false, true}) {
      HomographyEstimationOptions o;
      o.method = RobustMethod::kLoRansac;
      o.lo_ransac.lo_solver = solver;
      o.lo_ransac.signed_area_test = sign;
      ours(std::string("lo-ransac-") + (solver == LinearSolver::kDlt ? "dlt" : "convexdlt") +
               (sign ? "-sign" : ""),
           o, true, false);
    }
  }
  // Ablation: the same estimators without the final Levenberg-Marquardt polish (shows what the
  // polish adds, and the linear solvers' own accuracy).
  const auto ablation = [&](std::string name, HomographyEstimationOptions options) {
    options.polish = false;
    methods.push_back(
        Method{std::move(name), "ablation", true, [options](const PairData& p, std::uint64_t seed) {
                 return RunOurs(p, options, false, seed);
               }});
  };
  {
    HomographyEstimationOptions o;
    o.method = RobustMethod::kMEstimator;
    o.gnc.solver = LinearSolver::kConvexDlt;
    ablation("mest-convexdlt-minrect-nopolish", o);
    o.gnc.solver = LinearSolver::kDlt;
    ablation("mest-dlt-nopolish", o);
    o.method = RobustMethod::kLoRansac;
    o.lo_ransac.lo_solver = LinearSolver::kConvexDlt;
    ablation("lo-ransac-convexdlt-nopolish", o);
    o.lo_ransac.lo_solver = LinearSolver::kDlt;
    ablation("lo-ransac-dlt-nopolish", o);
  }
#endif
  const auto opencv = [&](std::string name, int flag, double thr, int iters, double conf) {
    const bool extra = name.find("-t5") != std::string::npos;
    methods.push_back(Method{
        std::move(name), extra ? "extra" : "opencv", false,
        [=](const PairData& p, std::uint64_t) { return RunOpenCv(p, flag, thr, iters, conf); }});
  };
  // RANSAC: the settings of Sec. 6.2 (5 px, 2500 iterations, p = 0.995). USAC flags:
  // findHomography's defaults (threshold 3 px, maxIters 2000, confidence 0.995).
  opencv("opencv-ransac", cv::RANSAC, 5.0, 2500, 0.995);
  opencv("opencv-usac-magsac", cv::USAC_MAGSAC, 3.0, 2000, 0.995);
  opencv("opencv-usac-accurate", cv::USAC_ACCURATE, 3.0, 2000, 0.995);
  // Not in "all": the USAC flags with the Sec. 6.2 settings, for a sensitivity check.
  opencv("opencv-usac-magsac-t5", cv::USAC_MAGSAC, 5.0, 2500, 0.995);
  opencv("opencv-usac-accurate-t5", cv::USAC_ACCURATE, 5.0, 2500, 0.995);
  return methods;
}

bool InDefaultSet(const Method& m) { return m.group != "extra"; }

std::vector<Method> SelectMethods(const std::string& list,
                                  std::vector<Method> all,
                                  const char* argv0) {
  std::string names;
  for (const Method& m : all) names += m.name + " ";
  std::vector<Method> selected;
  std::stringstream ss(list);
  std::string token;
  const auto add = [&](const Method& m) {
    for (const Method& s : selected)
      if (s.name == m.name) return;
    selected.push_back(m);
  };
  while (std::getline(ss, token, ',')) {
    if (token.empty()) continue;
    bool found = false;
    for (const Method& m : all) {
      if ((token == "all" && InDefaultSet(m)) || token == m.group || token == m.name) {
        add(m);
        found = true;
      }
    }
    if (!found) {
      std::fprintf(stderr, "unknown method '%s'\n", token.c_str());
      Usage(argv0, names);
    }
  }
  return selected;
}

// ---------------------------------------------------------------------------------------------
// Evaluation.

struct Record {
  bool ok = false;
  bool implausible = false;
  bool guard_rejected = false;
  double nspt = 1.0;
  double corner_px = 0.0;  // Capped at the image-2 diagonal; failures at the cap.
  double f1 = 0.0;
  double time_ms = 0.0;
  int num_inliers = 0;
  std::string status;
};

double F1Score(const std::vector<char>& predicted, const std::vector<char>& truth) {
  int tp = 0, fp = 0, fn = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    const bool p = i < predicted.size() && predicted[i] != 0;
    const bool t = truth[i] != 0;
    tp += p && t;
    fp += p && !t;
    fn += !p && t;
  }
  if (tp + fp + fn == 0) return 1.0;
  return 2.0 * tp / (2.0 * tp + fp + fn);
}

Record Evaluate(const PairData& pair, const Outcome& out, double time_ms) {
  Record r;
  r.status = out.status;
  std::replace(r.status.begin(), r.status.end(), ',', ';');  // CSV-safe.
  std::replace(r.status.begin(), r.status.end(), '\n', ' ');
  r.time_ms = time_ms;
  r.guard_rejected = out.guard_rejected;
  const double cap = std::hypot(pair.image2.width_px, pair.image2.height_px);
  r.corner_px = cap;
  if (!out.ok) return r;
  r.ok = true;
  const std::array<Point2, 4> frame = ImageCorners(pair.image1.width_px, pair.image1.height_px);
  r.implausible = !MapsConvexPolygonToConvex(out.H, frame) || !IsCheiralOverRegion(out.H, frame);
  r.nspt = Nspt(pair.H_gt, out.H, pair.image1, pair.image2);
  const double corner = MeanCornerError(pair.H_gt, out.H, pair.image1);
  r.corner_px = std::isfinite(corner) ? std::min(corner, cap) : cap;
  r.f1 = F1Score(out.mask, pair.gt_inlier);
  for (char c : out.mask) r.num_inliers += c != 0;
  return r;
}

double Mean(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}
double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Summary of one run (one seed) of a method over all pairs.
struct Summary {
  double nspt_mean = 0, nspt_median = 0, corner_mean = 0, corner_median = 0;
  double below1 = 0, below3 = 0, below5 = 0;  // Fractions of pairs.
  double f1_mean = 0, time_median_ms = 0, time_mean_ms = 0;
  double failures = 0, implausible = 0, guard_rejected = 0;
};

Summary Summarize(const std::vector<Record>& records) {
  std::vector<double> nspt, corner, f1, time;
  Summary s;
  for (const Record& r : records) {
    nspt.push_back(r.nspt);
    corner.push_back(r.corner_px);
    f1.push_back(r.f1);
    time.push_back(r.time_ms);
    s.below1 += r.ok && r.corner_px < 1.0;
    s.below3 += r.ok && r.corner_px < 3.0;
    s.below5 += r.ok && r.corner_px < 5.0;
    s.failures += !r.ok;
    s.implausible += r.ok && r.implausible;
    s.guard_rejected += r.guard_rejected;
  }
  const double n = std::max<double>(1.0, static_cast<double>(records.size()));
  s.below1 /= n;
  s.below3 /= n;
  s.below5 /= n;
  s.nspt_mean = Mean(nspt);
  s.nspt_median = Median(nspt);
  s.corner_mean = Mean(corner);
  s.corner_median = Median(corner);
  s.f1_mean = Mean(f1);
  s.time_median_ms = Median(time);
  s.time_mean_ms = Mean(time);
  return s;
}

struct MethodResult {
  const Method* method = nullptr;
  int runs = 0;
  std::vector<std::vector<Record>> records;  // [run][pair].
  Summary mean;                              // Means over runs.
  Summary min, max;                          // Per field over runs (counts of interest).
};

// Fills mean/min/max from the records of the pairs with keep[p] (all when keep is empty).
void Aggregate(MethodResult* mr, const std::vector<char>& keep = {}) {
  std::vector<Summary> s;
  for (const auto& run : mr->records) {
    std::vector<Record> subset;
    for (size_t p = 0; p < run.size(); ++p)
      if (keep.empty() || keep[p]) subset.push_back(run[p]);
    s.push_back(Summarize(subset));
  }
  const auto field = [&](double Summary::*f, Summary* mean, Summary* mn, Summary* mx) {
    std::vector<double> v;
    for (const Summary& x : s) v.push_back(x.*f);
    mean->*f = Mean(v);
    mn->*f = *std::min_element(v.begin(), v.end());
    mx->*f = *std::max_element(v.begin(), v.end());
  };
  for (double Summary::*f :
       {&Summary::nspt_mean, &Summary::nspt_median, &Summary::corner_mean, &Summary::corner_median,
        &Summary::below1, &Summary::below3, &Summary::below5, &Summary::f1_mean,
        &Summary::time_median_ms, &Summary::time_mean_ms, &Summary::failures, &Summary::implausible,
        &Summary::guard_rejected}) {
    field(f, &mr->mean, &mr->min, &mr->max);
  }
}

std::string Format(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), format, value);
  return buffer;
}

// "1.3 (0-3)" for a count averaged over runs, or "2" for a single run.
std::string CountCell(const MethodResult& mr, double Summary::*f) {
  if (mr.runs == 1) return Format("%.0f", mr.mean.*f);
  if (mr.min.*f == mr.max.*f) return Format("%.0f", mr.mean.*f);
  return Format("%.1f", mr.mean.*f) + " (" + Format("%.0f", mr.min.*f) + "-" +
         Format("%.0f", mr.max.*f) + ")";
}

std::string SummaryTable(const std::vector<MethodResult>& results, size_t num_pairs) {
  std::ostringstream md;
  md << "| method | runs | NSPT mean | NSPT median | corner err mean (px) | corner err median (px)"
        " | <1 px | <3 px | <5 px | inlier F1 | time median (ms) | time mean (ms) | failures |"
        " implausible |\n";
  md << "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const MethodResult& mr : results) {
    const Summary& s = mr.mean;
    const double n = static_cast<double>(num_pairs);
    md << "| " << mr.method->name << " | " << mr.runs << " | " << Format("%.5f", s.nspt_mean)
       << " | " << Format("%.5f", s.nspt_median) << " | " << Format("%.2f", s.corner_mean) << " | "
       << Format("%.2f", s.corner_median) << " | "
       << Format(mr.runs == 1 ? "%.0f" : "%.1f", s.below1 * n) << " | "
       << Format(mr.runs == 1 ? "%.0f" : "%.1f", s.below3 * n) << " | "
       << Format(mr.runs == 1 ? "%.0f" : "%.1f", s.below5 * n) << " | " << Format("%.4f", s.f1_mean)
       << " | " << Format("%.2f", s.time_median_ms) << " | " << Format("%.2f", s.time_mean_ms)
       << " | " << CountCell(mr, &Summary::failures);
    if (mr.mean.guard_rejected > 0)
      md << " (guard " << CountCell(mr, &Summary::guard_rejected) << ")";
    md << " | " << CountCell(mr, &Summary::implausible) << " |\n";
  }
  return md.str();
}

// The targets of our issue, for ours-default against the OpenCV methods of the default set.
std::string TargetReport(const std::vector<MethodResult>& results,
                         size_t num_pairs,
                         const char* scope) {
  const MethodResult* ours = nullptr;
  std::vector<const MethodResult*> cv;
  for (const MethodResult& mr : results) {
    if (mr.method->name == "ours-default") ours = &mr;
    if (mr.method->group == "opencv") cv.push_back(&mr);
  }
  if (ours == nullptr || cv.empty()) return {};
  const double n = static_cast<double>(num_pairs);
  std::ostringstream md;
  md << "Targets (" << scope << "), ours-default vs OpenCV:\n\n";
  const auto verdict = [](bool met) { return met ? "**met**" : "**missed**"; };
  // 1. Implausible outputs.
  md << "- zero implausible outputs: ours " << Format("%.1f", ours->mean.implausible)
     << " (OpenCV:";
  for (const MethodResult* c : cv)
    md << " " << c->method->name << " " << Format("%.0f", c->mean.implausible);
  md << ") -> " << verdict(ours->max.implausible == 0)
     << "; failures of ours: " << Format("%.1f", ours->mean.failures) << " (guard rejections "
     << Format("%.1f", ours->mean.guard_rejected) << ")\n";
  // 2. Pairs under 3 px and mean NSPT.
  const MethodResult* best3 = cv.front();
  const MethodResult* best_nspt = cv.front();
  for (const MethodResult* c : cv) {
    if (c->mean.below3 > best3->mean.below3) best3 = c;
    if (c->mean.nspt_mean < best_nspt->mean.nspt_mean) best_nspt = c;
  }
  const double ours3 = ours->mean.below3 * n, cv3 = best3->mean.below3 * n;
  md << "- corner error < 3 px on at least as many pairs as the best OpenCV method: ours "
     << Format("%.1f", ours3) << " vs " << best3->method->name << " " << Format("%.0f", cv3)
     << " -> " << verdict(ours3 >= cv3);
  if (ours3 < cv3) md << " by " << Format("%.1f", cv3 - ours3) << " pair(s)";
  md << "\n";
  md << "- lower mean NSPT than the best OpenCV method: ours "
     << Format("%.5f", ours->mean.nspt_mean) << " vs " << best_nspt->method->name << " "
     << Format("%.5f", best_nspt->mean.nspt_mean) << " -> "
     << verdict(ours->mean.nspt_mean < best_nspt->mean.nspt_mean);
  if (!(ours->mean.nspt_mean < best_nspt->mean.nspt_mean))
    md << " by " << Format("%.5f", ours->mean.nspt_mean - best_nspt->mean.nspt_mean) << " ("
       << Format("%.2f", ours->mean.nspt_mean / best_nspt->mean.nspt_mean) << "x)";
  md << "\n";
  // 3. Time.
  for (const MethodResult* c : cv) {
    if (c->method->name != "opencv-usac-magsac") continue;
    md << "- median time per pair <= USAC_MAGSAC: ours "
       << Format("%.3f", ours->mean.time_median_ms) << " ms vs "
       << Format("%.3f", c->mean.time_median_ms) << " ms -> "
       << verdict(ours->mean.time_median_ms <= c->mean.time_median_ms);
    if (ours->mean.time_median_ms > c->mean.time_median_ms)
      md << " by " << Format("%.3f", ours->mean.time_median_ms - c->mean.time_median_ms) << " ms ("
         << Format("%.2f", ours->mean.time_median_ms / c->mean.time_median_ms) << "x)";
    md << "\n";
  }
  return md.str();
}

// Per-pair table: mean corner error over runs; "xK" = K runs failed, "!K" = K runs implausible.
std::string PairTable(const std::vector<MethodResult>& results,
                      const std::vector<PairData>& pairs) {
  std::ostringstream md;
  md << "| pair | matches | GT inliers |";
  for (const MethodResult& mr : results) md << " " << mr.method->name << " |";
  md << "\n|---|---:|---:|";
  for (size_t k = 0; k < results.size(); ++k) md << "---:|";
  md << "\n";
  for (size_t p = 0; p < pairs.size(); ++p) {
    md << "| " << pairs[p].Name() << " | " << pairs[p].src.size() << " | "
       << pairs[p].num_gt_inliers
       << " (" +
              Format("%.0f", pairs[p].src.empty() ? 0.0
                                                  : 100.0 * pairs[p].num_gt_inliers /
                                                        static_cast<double>(pairs[p].src.size())) +
              "%) |";
    for (const MethodResult& mr : results) {
      std::vector<double> corner;
      int failed = 0, implausible = 0;
      for (const auto& run : mr.records) {
        corner.push_back(run[p].corner_px);
        failed += !run[p].ok;
        implausible += run[p].ok && run[p].implausible;
      }
      const double c = Mean(corner);
      md << " " << (c >= 100.0 ? Format("%.0f", c) : Format("%.2f", c));
      if (failed > 0) md << " x" << failed;
      if (implausible > 0) md << " !" << implausible;
      md << " |";
    }
    md << "\n";
  }
  return md.str();
}

// ---------------------------------------------------------------------------------------------
// Low-inlier study (--low-inlier; issue 18): the estimators at 30 / 10 / 5 / 2 % inliers on
//   - "oxford+outliers": every Oxford pair with >= 20 ground-truth inliers, cut to 1000 matches
//     per ratio r: n_in = min(#GT inliers, round(1000 r)) GT inliers (seeded random subset),
//     n_in (1 - r) / r outliers: the pair's own non-GT matches first (random subset), topped
//     up with uniform random points in the image-1 / image-2 frames. Quality: the real SIFT
//     distance ratio for real matches; an added outlier draws the ratio of a random real
//     outlier of the pair (so added outliers look like real ones; U(0.5, 0.8) if there is
//     none). When the pair has fewer than 1000 r GT inliers, the instance has n_in / r < 1000
//     matches.
//   - "synthetic": the Fig. 5 scene (phi = 30 and 60 deg, 1000 x 1000 px, sigma = 1 px, the two
//     twisted corners) with round(1000 r) - 2 true inliers and uniform outliers in both frames
//     up to 1000 matches; image 1 is the bounding box of the plane's projection (see
//     SyntheticInstance). Quality model: inliers ~ U(0.3, 0.9), outliers ~ U(0.5, 1.0).
// The ratio is the fraction of GT inliers among the matches. Success: corner error < 5 px.
// Everything is seeded (convexstitch::Rng) and every method sees the same instances.

constexpr double kStudyRatios[] = {0.30, 0.10, 0.05, 0.02};
constexpr int kStudyMatches = 1000;
constexpr double kStudySuccessPx = 5.0;

struct StudySet {
  std::string name;  // "oxford+outliers" or "synthetic".
  double ratio = 0.0;
  std::vector<PairData> instances;
};

void FinishInstance(PairData* p) {
  p->src_cv.clear();
  p->dst_cv.clear();
  for (size_t i = 0; i < p->src.size(); ++i) {
    p->src_cv.emplace_back(static_cast<float>(p->src[i].x()), static_cast<float>(p->src[i].y()));
    p->dst_cv.emplace_back(static_cast<float>(p->dst[i].x()), static_cast<float>(p->dst[i].y()));
  }
  p->num_gt_inliers = 0;
  for (char c : p->gt_inlier) p->num_gt_inliers += c;
}

// Shuffles the instance's matches (seeded), so that the order carries no information.
void ShuffleInstance(PairData* p, Rng* rng) {
  for (size_t i = p->src.size(); i > 1; --i) {
    const size_t j = rng->UniformInt(static_cast<std::uint32_t>(i));
    std::swap(p->src[i - 1], p->src[j]);
    std::swap(p->dst[i - 1], p->dst[j]);
    std::swap(p->gt_inlier[i - 1], p->gt_inlier[j]);
    std::swap(p->quality[i - 1], p->quality[j]);
  }
}

std::vector<int> RandomSubset(std::vector<int> v, int k, Rng* rng) {
  k = std::min<int>(k, static_cast<int>(v.size()));
  for (int i = 0; i < k; ++i) {
    const int j = i + static_cast<int>(rng->UniformInt(static_cast<std::uint32_t>(v.size() - i)));
    std::swap(v[i], v[j]);
  }
  v.resize(k);
  return v;
}

PairData OxfordWithOutliers(const PairData& pair, double ratio, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<int> in, out;
  for (int i = 0; i < static_cast<int>(pair.src.size()); ++i)
    (pair.gt_inlier[i] ? in : out).push_back(i);
  const int n_in = std::min<int>(static_cast<int>(in.size()),
                                 static_cast<int>(std::lround(kStudyMatches * ratio)));
  const int n_out = static_cast<int>(std::lround(n_in * (1.0 - ratio) / ratio));
  PairData p;
  p.sequence = pair.sequence;
  p.index = pair.index;
  p.image1 = pair.image1;
  p.image2 = pair.image2;
  p.H_gt = pair.H_gt;
  const auto add = [&](int i) {
    p.src.push_back(pair.src[i]);
    p.dst.push_back(pair.dst[i]);
    p.gt_inlier.push_back(pair.gt_inlier[i]);
    p.quality.push_back(pair.quality[i]);
  };
  for (int i : RandomSubset(in, n_in, &rng)) add(i);
  for (int i : RandomSubset(out, n_out, &rng)) add(i);
  while (static_cast<int>(p.src.size()) < n_in + n_out) {
    const Point2 a(rng.UniformDouble() * pair.image1.width_px,
                   rng.UniformDouble() * pair.image1.height_px);
    const Point2 b(rng.UniformDouble() * pair.image2.width_px,
                   rng.UniformDouble() * pair.image2.height_px);
    const bool is_in = ForwardTransferError(pair.H_gt, a, b) < kGtInlierThresholdPx;
    p.src.push_back(a);
    p.dst.push_back(b);
    p.gt_inlier.push_back(is_in ? 1 : 0);
    p.quality.push_back(
        out.empty() ? 0.5 + 0.3 * rng.UniformDouble()
                    : pair.quality[out[rng.UniformInt(static_cast<std::uint32_t>(out.size()))]]);
  }
  ShuffleInstance(&p, &rng);
  FinishInstance(&p);
  return p;
}

PairData SyntheticInstance(double phi_deg, double ratio, std::uint64_t seed) {
  // 1 px, not Fig. 6's 2 px: at 2 px the foreshortened view's noise, magnified by H, leaves
  // most true matches beyond 5 px (measured: 78 of 298 at phi = 80 deg), which no estimator can
  // turn into a < 5 px corner error.
  constexpr double kSigmaPx = 1.0;
  const int n_in = static_cast<int>(std::lround(kStudyMatches * ratio));
  const test::Scene scene = test::MakeFig5Scene(phi_deg, n_in - 2, kSigmaPx, seed);
  // Image 1 is cut to the bounding box of the plane's projection (of the noise-free inliers):
  // at steep phi the plane covers a band of the 1000 x 1000 frame and its horizon can cross
  // the frame, so the frame's corners (corner error, guard, plausibility) would measure an
  // extrapolation far off the plane.
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
  for (size_t i = 0; i < scene.src.size(); ++i) {
    if (!scene.is_inlier[i]) continue;
    lo = lo.cwiseMin(scene.src_clean[i]);
    hi = hi.cwiseMax(scene.src_clean[i]);
  }
  Eigen::Matrix3d T = Eigen::Matrix3d::Identity();  // Image-1 shift: x' = x - lo.
  T(0, 2) = -lo.x();
  T(1, 2) = -lo.y();
  Rng rng(DeriveSeed(seed, 1));
  PairData p;
  p.sequence = "fig5-phi" + std::to_string(static_cast<int>(phi_deg));
  p.image1 = ImageSize{static_cast<int>(std::ceil(hi.x() - lo.x())),
                       static_cast<int>(std::ceil(hi.y() - lo.y()))};
  p.image2 = ImageSize{scene.image_width_px, scene.image_height_px};
  p.H_gt = scene.H_dst_from_src * T.inverse();
  for (const Point2& s : scene.src) p.src.push_back(s - lo);
  p.dst = scene.dst;
  p.gt_inlier = scene.is_inlier;
  while (static_cast<int>(p.src.size()) < kStudyMatches) {
    p.src.emplace_back(rng.UniformDouble() * p.image1.width_px,
                       rng.UniformDouble() * p.image1.height_px);
    p.dst.emplace_back(rng.UniformDouble() * p.image2.width_px,
                       rng.UniformDouble() * p.image2.height_px);
    p.gt_inlier.push_back(0);
  }
  for (char c : p.gt_inlier) {
    p.quality.push_back(c ? 0.3 + 0.6 * rng.UniformDouble() : 0.5 + 0.5 * rng.UniformDouble());
  }
  ShuffleInstance(&p, &rng);
  FinishInstance(&p);
  return p;
}

std::vector<StudySet> MakeStudySets(const std::vector<PairData>& pairs, int synthetic_trials) {
  std::vector<StudySet> sets;
  constexpr std::uint64_t kStudySeed = 18;
  for (double ratio : kStudyRatios) {
    StudySet oxford{"oxford+outliers", ratio, {}};
    for (size_t k = 0; k < pairs.size(); ++k) {
      if (pairs[k].num_gt_inliers < 20) continue;
      oxford.instances.push_back(OxfordWithOutliers(
          pairs[k], ratio, DeriveSeed(kStudySeed, k, static_cast<std::uint64_t>(ratio * 1000))));
    }
    sets.push_back(std::move(oxford));
  }
  for (double ratio : kStudyRatios) {
    StudySet synthetic{"synthetic", ratio, {}};
    for (int t = 0; t < synthetic_trials; ++t) {
      for (double phi : {30.0, 60.0}) {
        synthetic.instances.push_back(SyntheticInstance(
            phi, ratio,
            DeriveSeed(kStudySeed + 1, static_cast<std::uint64_t>(t) * 2 + (phi > 50.0),
                       static_cast<std::uint64_t>(ratio * 1000))));
      }
    }
    sets.push_back(std::move(synthetic));
  }
  return sets;
}

std::string RunLowInlierStudy(const std::vector<PairData>& pairs,
                              const std::vector<Method>& methods,
                              int synthetic_trials) {
  const std::vector<StudySet> sets = MakeStudySets(pairs, synthetic_trials);
  std::ostringstream md;
  md << "| set | inlier ratio | instances | method | success (< 5 px) | corner err median (px) |"
        " time median (ms) | failures | implausible |\n";
  md << "|---|---:|---:|---|---:|---:|---:|---:|---:|\n";
  for (const StudySet& set : sets) {
    for (const Method& m : methods) {
      std::vector<double> corner, time;
      int success = 0, failures = 0, implausible = 0;
      for (size_t k = 0; k < set.instances.size(); ++k) {
        const PairData& p = set.instances[k];
        const std::uint64_t seed = DeriveSeed(kDefaultSeed, k);
        const auto start = std::chrono::steady_clock::now();
        const Outcome out = m.run(p, seed);
        const auto stop = std::chrono::steady_clock::now();
        const Record r =
            Evaluate(p, out, std::chrono::duration<double, std::milli>(stop - start).count());
        corner.push_back(r.corner_px);
        time.push_back(r.time_ms);
        // STUDY_DEBUG=1: the unsuccessful instances; STUDY_DEBUG=2: every instance.
        const char* debug = std::getenv("STUDY_DEBUG");
        if (debug != nullptr &&
            (std::string(debug) == "2" || !(r.ok && r.corner_px < kStudySuccessPx))) {
          // near: matches with a ground-truth error in [5, 10) px (near-inliers, not in the GT
          // set); inl-gt / inl-near: the returned inliers that are GT inliers / near-inliers.
          int near = 0, inl_gt = 0, inl_near = 0;
          for (size_t i = 0; i < p.src.size(); ++i) {
            const double e = ForwardTransferError(p.H_gt, p.src[i], p.dst[i]);
            const bool is_near = !p.gt_inlier[i] && e < 2.0 * kGtInlierThresholdPx;
            const bool returned = i < out.mask.size() && out.mask[i] != 0;
            near += is_near;
            inl_gt += returned && p.gt_inlier[i];
            inl_near += returned && is_near;
          }
          std::fprintf(stderr,
                       "    %s %s: %s corner %.1f inl %d gt %d t %.1f near %d inl-gt %d "
                       "inl-near %d\n",
                       m.name.c_str(), p.Name().c_str(), r.status.c_str(), r.corner_px,
                       r.num_inliers, p.num_gt_inliers, r.time_ms, near, inl_gt, inl_near);
        }
        success += r.ok && !r.implausible && r.corner_px < kStudySuccessPx;
        failures += !r.ok;
        implausible += r.ok && r.implausible;
      }
      const double n = std::max<double>(1.0, static_cast<double>(set.instances.size()));
      md << "| " << set.name << " | " << Format("%.0f", 100.0 * set.ratio) << " % | "
         << set.instances.size() << " | " << m.name << " | " << Format("%.1f", 100.0 * success / n)
         << " % | " << Format("%.2f", Median(corner)) << " | " << Format("%.2f", Median(time))
         << " | " << failures << " | " << implausible << " |\n";
      std::fprintf(stderr, "  %s %.0f%% %s: success %d/%zu\n", set.name.c_str(), 100.0 * set.ratio,
                   m.name.c_str(), success, set.instances.size());
    }
  }
  return md.str();
}

int Main(int argc, char** argv) {
  std::vector<Method> all = AllMethods();
  std::string names;
  for (const Method& m : all) names += m.name + (InDefaultSet(m) ? " " : " (extra) ");
  Flags flags;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) Usage(argv[0], names);
      return argv[++i];
    };
    if (arg == "--seeds") {
      flags.seeds = std::atoi(value().c_str());
      if (flags.seeds < 1) Usage(argv[0], names);
    } else if (arg == "--csv") {
      flags.csv_path = value();
    } else if (arg == "--pairs-csv") {
      flags.pairs_csv_path = value();
    } else if (arg == "--markdown") {
      flags.markdown_path = value();
    } else if (arg == "--time-repeats") {
      flags.time_repeats = std::atoi(value().c_str());
      if (flags.time_repeats < 1) Usage(argv[0], names);
    } else if (arg == "--min-gt-inliers") {
      flags.min_gt_inliers = std::atoi(value().c_str());
    } else if (arg == "--low-inlier") {
      flags.low_inlier_trials = std::atoi(value().c_str());
      if (flags.low_inlier_trials < 1) Usage(argv[0], names);
    } else if (arg == "--methods") {
      flags.methods = value();
    } else if (arg == "--help" || arg == "-h" || (!arg.empty() && arg[0] == '-')) {
      Usage(argv[0], names);
    } else if (flags.dataset_dir.empty()) {
      flags.dataset_dir = arg;
    } else {
      Usage(argv[0], names);
    }
  }
  if (flags.dataset_dir.empty()) Usage(argv[0], names);
  if (!fs::is_directory(flags.dataset_dir)) {
    std::fprintf(stderr, "not a directory: %s\n", flags.dataset_dir.c_str());
    return 1;
  }
  const std::vector<Method> methods = SelectMethods(flags.methods, all, argv[0]);

  // One thread: our estimators are single-threaded; timings compare like with like.
  cv::setNumThreads(1);
  std::fprintf(stderr, "SIFT + matching (once per pair)...\n");
  double feature_seconds = 0.0;
  const std::vector<PairData> pairs = LoadDataset(flags.dataset_dir, &feature_seconds);
  if (pairs.empty()) {
    std::fprintf(stderr, "no pairs found under %s\n", flags.dataset_dir.c_str());
    return 1;
  }
  std::fprintf(stderr, "%zu pairs, features and matches in %.1f s\n", pairs.size(),
               feature_seconds);

  if (flags.low_inlier_trials > 0) {
    const std::string table = RunLowInlierStudy(pairs, methods, flags.low_inlier_trials);
    std::printf("%s", table.c_str());
    if (!flags.markdown_path.empty()) std::ofstream(flags.markdown_path) << table;
    return 0;
  }

  std::vector<MethodResult> results;
  const auto bench_t0 = std::chrono::steady_clock::now();
  for (const Method& m : methods) {
    MethodResult mr;
    mr.method = &m;
    mr.runs = m.randomized ? flags.seeds : 1;
    const auto t0 = std::chrono::steady_clock::now();
    for (int run = 0; run < mr.runs; ++run) {
      // Run 0 uses the library's default seed, so that it matches a plain CLI call.
#ifndef CONVEXSTITCH_BENCH_OXFORD_OPENCV_ONLY
      const std::uint64_t seed = kDefaultSeed + static_cast<std::uint64_t>(run);
#else
      const std::uint64_t seed = static_cast<std::uint64_t>(run);
#endif
      std::vector<Record> records;
      for (const PairData& pair : pairs) {
        Outcome out;
        double best_ms = std::numeric_limits<double>::infinity();
        for (int repeat = 0; repeat < flags.time_repeats; ++repeat) {
          const auto start = std::chrono::steady_clock::now();
          out = m.run(pair, seed);
          const auto stop = std::chrono::steady_clock::now();
          best_ms =
              std::min(best_ms, std::chrono::duration<double, std::milli>(stop - start).count());
        }
        records.push_back(Evaluate(pair, out, best_ms));
      }
      mr.records.push_back(std::move(records));
    }
    Aggregate(&mr);
    std::fprintf(stderr, "%-32s %2d run(s) in %6.1f s\n", m.name.c_str(), mr.runs,
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    results.push_back(std::move(mr));
  }
  const double bench_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - bench_t0).count();

  std::ostringstream md;
  int gt_total = 0, matches_total = 0;
  for (const PairData& p : pairs) {
    gt_total += p.num_gt_inliers;
    matches_total += static_cast<int>(p.src.size());
  }
  md << "bench_oxford: " << pairs.size() << " pairs (img1 -> imgN) from " << flags.dataset_dir
     << "; SIFT (OpenCV " << CV_VERSION << ", defaults, <= " << kMaxKeypoints
     << " strongest keypoints), BF L2 2-NN + ratio " << kLoweRatio << ", GT inliers: forward "
     << "error < " << kGtInlierThresholdPx << " px (" << matches_total << " matches, " << gt_total
     << " GT inliers in total). Randomized methods: " << flags.seeds
     << " seeds, means over seeds (counts: mean (min-max)); OpenCV and deterministic methods: "
        "1 run. Features: "
     << Format("%.1f", feature_seconds) << " s; estimation: " << Format("%.1f", bench_seconds)
     << " s.\n\n";
  md << "Failures count as NSPT 1 and corner error = image-2 diagonal (corner errors are capped "
        "there). Corner-error columns <1/<3/<5 px: number of pairs (of "
     << pairs.size()
     << "; mean over seeds). Implausible: returned H does not map the image-1 "
        "frame to a convex, same-orientation quadrilateral or violates cheirality over it.\n\n";
  md << SummaryTable(results, pairs.size());
  md << "\n" << TargetReport(results, pairs.size(), "all pairs");
  std::vector<char> keep(pairs.size());
  size_t num_kept = 0;
  std::string dropped;
  for (size_t p = 0; p < pairs.size(); ++p) {
    keep[p] = pairs[p].num_gt_inliers >= flags.min_gt_inliers ? 1 : 0;
    num_kept += keep[p];
    if (!keep[p]) {
      if (!dropped.empty()) dropped += ", ";
      dropped += pairs[p].Name();
    }
  }
  std::vector<MethodResult> subset = results;
  if (num_kept > 0 && num_kept < pairs.size()) {
    for (MethodResult& mr : subset) Aggregate(&mr, keep);
    md << "\nThe " << num_kept << " pairs with >= " << flags.min_gt_inliers
       << " ground-truth inliers (without " << dropped << "):\n\n";
    md << SummaryTable(subset, num_kept);
    md << "\n" << TargetReport(subset, num_kept, "pairs with enough GT inliers");
  }
  md << "\nPer pair: mean corner error over runs (px, capped at the image-2 diagonal); xK = K runs "
        "failed, !K = K runs implausible.\n\n";
  md << PairTable(results, pairs);
  std::printf("%s", md.str().c_str());

  if (!flags.markdown_path.empty()) {
    std::ofstream out(flags.markdown_path);
    if (!out) {
      std::fprintf(stderr, "cannot write %s\n", flags.markdown_path.c_str());
      return 1;
    }
    out << md.str();
  }
  if (!flags.csv_path.empty()) {
    std::ofstream csv(flags.csv_path);
    if (!csv) {
      std::fprintf(stderr, "cannot write %s\n", flags.csv_path.c_str());
      return 1;
    }
    csv << "method,group,runs,pairs,nspt_mean,nspt_median,corner_mean_px,corner_median_px,"
           "frac_below_1px,frac_below_3px,frac_below_5px,f1_mean,time_median_ms,time_mean_ms,"
           "failures_mean,failures_min,failures_max,implausible_mean,implausible_min,"
           "implausible_max,guard_rejected_mean\n";
    for (const MethodResult& mr : results) {
      const Summary& s = mr.mean;
      char line[1024];
      std::snprintf(line, sizeof(line),
                    "%s,%s,%d,%zu,%.9g,%.9g,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.3f,%.0f,"
                    "%.0f,%.3f,%.0f,%.0f,%.3f\n",
                    mr.method->name.c_str(), mr.method->group.c_str(), mr.runs, pairs.size(),
                    s.nspt_mean, s.nspt_median, s.corner_mean, s.corner_median, s.below1, s.below3,
                    s.below5, s.f1_mean, s.time_median_ms, s.time_mean_ms, s.failures,
                    mr.min.failures, mr.max.failures, s.implausible, mr.min.implausible,
                    mr.max.implausible, s.guard_rejected);
      csv << line;
    }
    std::fprintf(stderr, "CSV written to %s\n", flags.csv_path.c_str());
  }
  if (!flags.pairs_csv_path.empty()) {
    std::ofstream csv(flags.pairs_csv_path);
    if (!csv) {
      std::fprintf(stderr, "cannot write %s\n", flags.pairs_csv_path.c_str());
      return 1;
    }
    csv << "method,sequence,pair,run,matches,gt_inliers,status,ok,implausible,nspt,corner_px,"
           "f1,num_inliers,time_ms\n";
    for (const MethodResult& mr : results) {
      for (int run = 0; run < mr.runs; ++run) {
        for (size_t p = 0; p < pairs.size(); ++p) {
          const Record& r = mr.records[run][p];
          char line[512];
          std::snprintf(line, sizeof(line), "%s,%s,%d,%d,%zu,%d,%s,%d,%d,%.9g,%.6f,%.6f,%d,%.6f\n",
                        mr.method->name.c_str(), pairs[p].sequence.c_str(), pairs[p].index, run,
                        pairs[p].src.size(), pairs[p].num_gt_inliers, r.status.c_str(),
                        r.ok ? 1 : 0, r.implausible ? 1 : 0, r.nspt, r.corner_px, r.f1,
                        r.num_inliers, r.time_ms);
          csv << line;
        }
      }
    }
    std::fprintf(stderr, "per-pair CSV written to %s\n", flags.pairs_csv_path.c_str());
  }
  return 0;
}

}  // namespace
}  // namespace convexstitch

int main(int argc, char** argv) { return convexstitch::Main(argc, argv); }
