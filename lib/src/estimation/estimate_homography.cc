#include "convexstitch/estimation/estimate_homography.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "convexstitch/estimation/solvers/convex_dlt.h"
#include "convexstitch/estimation/solvers/dlt.h"
#include "internal/enum_names.h"

namespace convexstitch {
namespace {

// GNC is kept over its LO-RANSAC seed only if it keeps at least this fraction of the seed's
// support; below it, GNC has drifted to another model (observed on pairs with few inliers).
constexpr double kMinGncSupportRatio = 0.9;

// Recomputes mask and count from H: forward transfer error <= threshold (the one definition of
// "inlier" every method reports, OpenCV #25546).
int RecomputeMask(const Eigen::Matrix3d& H,
                  std::span<const Point2> src,
                  std::span<const Point2> dst,
                  double threshold_px,
                  std::vector<char>* mask) {
  mask->assign(src.size(), 0);
  int count = 0;
  for (size_t i = 0; i < src.size(); ++i) {
    if (ForwardTransferError(H, src[i], dst[i]) <= threshold_px) {
      (*mask)[i] = 1;
      ++count;
    }
  }
  return count;
}

void SelectInliers(std::span<const Point2> src,
                   std::span<const Point2> dst,
                   const std::vector<char>& mask,
                   Points2* src_in,
                   Points2* dst_in) {
  src_in->clear();
  dst_in->clear();
  for (size_t i = 0; i < mask.size(); ++i) {
    if (!mask[i]) continue;
    src_in->push_back(src[i]);
    dst_in->push_back(dst[i]);
  }
}

RobustHomographyResult SolveAll(std::span<const Point2> src,
                                std::span<const Point2> dst,
                                const GncOptions& gnc) {
  const HomographySolverResult solved =
      gnc.solver == LinearSolver::kDlt ? SolveHomographyDlt(src, dst)
                                       : SolveHomographyConvexDlt(src, dst, {}, gnc.convex_dlt);
  RobustHomographyResult result;
  result.status = solved.status;
  result.message = solved.message;
  result.H_dst_from_src = solved.H_dst_from_src;
  result.num_points = static_cast<int>(src.size());
  result.iterations = 1;
  return result;
}

RobustHomographyResult RunMEstimator(std::span<const Point2> src,
                                     std::span<const Point2> dst,
                                     const HomographyEstimationOptions& options,
                                     std::span<const double> quality) {
  if (!options.seed_gnc_with_lo_ransac) {
    RobustHomographyResult gnc = EstimateHomographyGnc(src, dst, options.gnc);
    gnc.notes.emplace_back("gnc started from all matches");
    return gnc;
  }
  LoRansacOptions seed_options = options.lo_ransac;
  seed_options.max_iterations = std::min(seed_options.max_iterations, options.seed_max_iterations);
  seed_options.min_iterations = std::min(seed_options.min_iterations, seed_options.max_iterations);
  seed_options.signed_area_test = options.seed_signed_area_test;
  seed_options.lo_solver = options.seed_lo_solver;
  RobustHomographyResult seed = EstimateHomographyLoRansac(src, dst, seed_options, quality);
  if (!seed.ok()) {
    // No consensus to seed from: GNC from all matches is the only remaining option.
    RobustHomographyResult gnc = EstimateHomographyGnc(src, dst, options.gnc);
    gnc.notes.emplace_back("lo-ransac seed failed (" + seed.message +
                           "); gnc started from all matches");
    return gnc;
  }
  std::vector<double> prior(seed.inlier_mask.begin(), seed.inlier_mask.end());
  RobustHomographyResult gnc = EstimateHomographyGnc(src, dst, options.gnc, prior);
  if (!gnc.ok()) {
    seed.notes.emplace_back("gnc failed (" + gnc.message + "); returned the lo-ransac seed");
    return seed;
  }
  std::vector<char> mask;
  const int seed_support =
      RecomputeMask(seed.H_dst_from_src, src, dst, options.inlier_threshold_px, &mask);
  const int gnc_support =
      RecomputeMask(gnc.H_dst_from_src, src, dst, options.inlier_threshold_px, &mask);
  if (gnc_support < kMinGncSupportRatio * seed_support) {
    seed.notes.emplace_back("gnc lost support (" + std::to_string(gnc_support) + " vs " +
                            std::to_string(seed_support) +
                            " inliers of the lo-ransac seed); returned the seed");
    seed.iterations += gnc.iterations;
    return seed;
  }
  gnc.notes.emplace_back("gnc seeded by lo-ransac (" + std::to_string(seed_support) +
                         " seed inliers, " + std::to_string(seed.iterations) + " samples)");
  gnc.seed = seed.seed;
  gnc.num_lo_runs = seed.num_lo_runs;
  gnc.sprt_rejections = seed.sprt_rejections;
  gnc.prosac = seed.prosac;
  return gnc;
}

// The sigma-consensus++ final weighting of the M-estimator (HomographyEstimationOptions::
// sigma_consensus): replaces result's model only when it keeps the support and passes the guard,
// so that it cannot make the output implausible or lose inliers.
void ApplySigmaConsensus(std::span<const Point2> src,
                         std::span<const Point2> dst,
                         const HomographyEstimationOptions& options,
                         RobustHomographyResult* result) {
  std::vector<char> mask;
  const int support =
      RecomputeMask(result->H_dst_from_src, src, dst, options.inlier_threshold_px, &mask);
  const SigmaConsensusResult sigma = RefineHomographySigmaConsensus(
      src, dst, result->H_dst_from_src, options.sigma_consensus_threshold_px,
      options.sigma_consensus_iterations, options.gnc.solver, options.gnc.convex_dlt);
  if (!sigma.ok()) {
    result->notes.emplace_back("sigma-consensus++ rejected (" + sigma.message + ")");
    return;
  }
  const int sigma_support =
      RecomputeMask(sigma.H_dst_from_src, src, dst, options.inlier_threshold_px, &mask);
  Points2 src_in, dst_in;
  SelectInliers(src, dst, mask, &src_in, &dst_in);
  if (sigma_support < support ||
      !CheckPlausibleWarp(sigma.H_dst_from_src, src_in, options.image1, options.guard).accepted) {
    result->notes.emplace_back("sigma-consensus++ rejected (lost support or implausible)");
    return;
  }
  result->H_dst_from_src = sigma.H_dst_from_src;
  result->notes.emplace_back("sigma-consensus++ final weighting (" +
                             std::to_string(sigma.iterations) + " steps)");
}

// sqrt(2 ln 2): the median of the norm of a 2-D isotropic Gaussian error of scale sigma
// (Rayleigh), in units of sigma.
constexpr double kRayleighMedian = 1.1774100225154747;

double RefitWeight(RefitWeighting weighting, double residual_px, double threshold_px) {
  if (!(residual_px <= threshold_px)) return 0.0;  // Also +inf.
  switch (weighting) {
    case RefitWeighting::kHard:
      return 1.0;
    case RefitWeighting::kSigmaConsensus:
      return SigmaConsensusWeight(residual_px, threshold_px);
    case RefitWeighting::kTukey:
      return GncWeight(GncWeightFunction::kTukeyBiweight, residual_px, threshold_px);
  }
  return 0.0;
}

// Whether more of the residuals `within` (all <= max_px) lie in (threshold_px, max_px] than a
// Rayleigh distribution of scale sigma_px truncated at max_px explains: observed > n p + 3
// sqrt(n p (1 - p)) + 1, p = (e^(-t^2 / 2 sigma^2) - e^(-T^2 / 2 sigma^2)) / (1 - e^(-T^2 / 2
// sigma^2)) the tail's probability (the + 1 keeps a single point from counting as a tail).
// False when threshold_px = max_px: the refit's threshold is then the consensus threshold, and
// near-inliers cannot be told from noise (a test from 2 sigma_hat there was measured: it refit
// such scenes and made them worse on average, docs/benchmarks.md).
bool HasExcessTail(const std::vector<double>& within,
                   double sigma_px,
                   double threshold_px,
                   double max_px) {
  if (!(threshold_px < max_px) || !(sigma_px > 0.0)) return false;
  const auto survival = [sigma_px](double r) {
    return std::exp(-r * r / (2.0 * sigma_px * sigma_px));
  };
  const double p = (survival(threshold_px) - survival(max_px)) / (1.0 - survival(max_px));
  const double n = static_cast<double>(within.size());
  int observed = 0;
  for (const double r : within) observed += r > threshold_px ? 1 : 0;
  return static_cast<double>(observed) > n * p + 3.0 * std::sqrt(n * p * (1.0 - p)) + 1.0;
}

// The final refit (HomographyEstimationOptions::refit_*): returns the refitted model, or H when
// no round was accepted. `note` says what happened.
Eigen::Matrix3d RefitFromNoiseScale(std::span<const Point2> src,
                                    std::span<const Point2> dst,
                                    const HomographyEstimationOptions& options,
                                    const Eigen::Matrix3d& H_initial,
                                    std::string* note) {
  Eigen::Matrix3d H = H_initial;
  std::vector<double> residuals(src.size()), within, weights(src.size());
  std::vector<char> mask(src.size());  // r_i <= t of the current round.
  Points2 src_in, dst_in;
  int rounds = 0;
  double threshold_px = options.inlier_threshold_px;
  *note = "refit: no round accepted";
  for (int round = 0; round < options.refit_iterations; ++round) {
    within.clear();
    for (size_t i = 0; i < src.size(); ++i) {
      residuals[i] = ForwardTransferError(H, src[i], dst[i]);
      if (residuals[i] <= options.inlier_threshold_px) within.push_back(residuals[i]);
    }
    if (within.empty()) break;
    std::nth_element(within.begin(), within.begin() + within.size() / 2, within.end());
    const double sigma_px = within[within.size() / 2] / kRayleighMedian;
    threshold_px = std::clamp(options.refit_noise_scale * sigma_px, options.refit_min_threshold_px,
                              options.inlier_threshold_px);
    if (options.refit_only_with_excess_tail &&
        !HasExcessTail(within, sigma_px, threshold_px, options.inlier_threshold_px)) {
      if (rounds == 0) *note = "refit: inlier residuals within Gaussian noise, not refitted";
      break;
    }
    int selected = 0;
    for (size_t i = 0; i < src.size(); ++i) {
      weights[i] = RefitWeight(options.refit_weighting, residuals[i], threshold_px);
      mask[i] = residuals[i] <= threshold_px ? 1 : 0;
      selected += mask[i];
    }
    if (selected < options.min_inliers) break;
    const RefineResult refined = RefineHomography(src, dst, weights, H, options.polish_options);
    if (!refined.ok()) break;
    SelectInliers(src, dst, mask, &src_in, &dst_in);
    if (!CheckPlausibleWarp(refined.H_dst_from_src, src_in, options.image1, options.guard)
             .accepted) {
      break;
    }
    H = refined.H_dst_from_src;
    ++rounds;
  }
  if (rounds > 0) {
    *note = "refit: " + std::to_string(rounds) + " rounds, last threshold " +
            std::to_string(threshold_px) + " px";
  }
  return H;
}

}  // namespace

std::string_view RobustMethodToString(RobustMethod method) {
  switch (method) {
    case RobustMethod::kNone:
      return "none";
    case RobustMethod::kMEstimator:
      return "mestimator";
    case RobustMethod::kLoRansac:
      return "lo-ransac";
  }
  return "unknown";
}

std::string_view RefitWeightingToString(RefitWeighting weighting) {
  switch (weighting) {
    case RefitWeighting::kHard:
      return "hard";
    case RefitWeighting::kSigmaConsensus:
      return "sigma-consensus";
    case RefitWeighting::kTukey:
      return "tukey";
  }
  return "unknown";
}

bool RefitWeightingFromString(std::string_view name, RefitWeighting* weighting) {
  return internal::EnumFromName(
      name, {RefitWeighting::kHard, RefitWeighting::kSigmaConsensus, RefitWeighting::kTukey},
      &RefitWeightingToString, weighting);
}

bool RobustMethodFromString(std::string_view name, RobustMethod* method) {
  return internal::EnumFromName(
      name, {RobustMethod::kNone, RobustMethod::kMEstimator, RobustMethod::kLoRansac},
      &RobustMethodToString, method);
}

bool HomographyEstimationOptions::Validate(std::string* why) const {
  const auto fail = [why](const char* text) {
    if (why != nullptr) *why = text;
    return false;
  };
  if (!(inlier_threshold_px > 0.0) || !std::isfinite(inlier_threshold_px)) {
    return fail("HomographyEstimationOptions::inlier_threshold_px must be finite and > 0");
  }
  if (min_inliers < 4) return fail("HomographyEstimationOptions::min_inliers must be >= 4");
  if (seed_lo_solver != LinearSolver::kDlt && seed_lo_solver != LinearSolver::kConvexDlt) {
    return fail("HomographyEstimationOptions::seed_lo_solver is not a known LinearSolver");
  }
  if (seed_max_iterations < 1) {
    return fail("HomographyEstimationOptions::seed_max_iterations must be >= 1");
  }
  if (sigma_consensus_iterations < 1) {
    return fail("HomographyEstimationOptions::sigma_consensus_iterations must be >= 1");
  }
  if (!(sigma_consensus_threshold_px > 0.0) || !std::isfinite(sigma_consensus_threshold_px)) {
    return fail("HomographyEstimationOptions::sigma_consensus_threshold_px must be finite and > 0");
  }
  if (refit_iterations < 0) {
    return fail("HomographyEstimationOptions::refit_iterations must be >= 0");
  }
  if (!(refit_noise_scale > 0.0) || !std::isfinite(refit_noise_scale)) {
    return fail("HomographyEstimationOptions::refit_noise_scale must be finite and > 0");
  }
  if (!(refit_min_threshold_px > 0.0) || !(refit_min_threshold_px <= inlier_threshold_px)) {
    return fail(
        "HomographyEstimationOptions::refit_min_threshold_px must be > 0 and <= "
        "inlier_threshold_px");
  }
  if (refit_weighting != RefitWeighting::kHard &&
      refit_weighting != RefitWeighting::kSigmaConsensus &&
      refit_weighting != RefitWeighting::kTukey) {
    return fail("HomographyEstimationOptions::refit_weighting is not a known RefitWeighting");
  }
  if (image1 && (image1->width_px <= 0 || image1->height_px <= 0)) {
    return fail("HomographyEstimationOptions::image1 must have a positive size");
  }
  return lo_ransac.Validate(why) && gnc.Validate(why) && polish_options.Validate(why) &&
         guard.Validate(why);
}

RobustHomographyResult EstimateHomography(std::span<const Point2> src,
                                          std::span<const Point2> dst,
                                          const HomographyEstimationOptions& options,
                                          std::span<const double> quality) {
  std::string why;
  CONVEXSTITCH_CHECK(options.Validate(&why), why);
  CONVEXSTITCH_CHECK(src.size() == dst.size(), "src and dst must have the same size");
  const auto start = std::chrono::steady_clock::now();

  RobustHomographyResult result;
  switch (options.method) {
    case RobustMethod::kNone:
      result = SolveAll(src, dst, options.gnc);
      break;
    case RobustMethod::kLoRansac:
      result = EstimateHomographyLoRansac(src, dst, options.lo_ransac, quality);
      break;
    case RobustMethod::kMEstimator:
      result = RunMEstimator(src, dst, options, quality);
      if (result.ok() && options.sigma_consensus) ApplySigmaConsensus(src, dst, options, &result);
      break;
  }
  result.num_points = static_cast<int>(src.size());
  if (result.ok()) {
    result.num_inliers = RecomputeMask(result.H_dst_from_src, src, dst, options.inlier_threshold_px,
                                       &result.inlier_mask);
    Points2 src_in, dst_in;
    SelectInliers(src, dst, result.inlier_mask, &src_in, &dst_in);
    if (options.polish && result.num_inliers >= 4) {
      // Final accuracy: the algebraic solve is biased; LM on the transfer error (Eq. 4) over
      // the inliers removes most of that bias. Kept only if it lowers the cost, keeps the
      // support and passes the guard, so the polish can never make the output worse.
      const RefineResult refined =
          RefineHomography(src_in, dst_in, {}, result.H_dst_from_src, options.polish_options);
      std::vector<char> refined_mask;
      const int refined_inliers = refined.ok()
                                      ? RecomputeMask(refined.H_dst_from_src, src, dst,
                                                      options.inlier_threshold_px, &refined_mask)
                                      : 0;
      if (refined.ok() && refined.final_cost < refined.initial_cost &&
          refined_inliers >= result.num_inliers &&
          CheckPlausibleWarp(refined.H_dst_from_src, src_in, options.image1, options.guard)
              .accepted) {
        result.H_dst_from_src = refined.H_dst_from_src;
        result.inlier_mask = std::move(refined_mask);
        result.num_inliers = refined_inliers;
        SelectInliers(src, dst, result.inlier_mask, &src_in, &dst_in);
        result.notes.emplace_back("polished by levenberg-marquardt (" +
                                  std::to_string(refined.iterations) + " iterations)");
      } else {
        result.notes.emplace_back("polish rejected (" +
                                  std::string(refined.ok() ? "no improvement, lost support "
                                                             "or implausible"
                                                           : refined.message) +
                                  ")");
      }
    }
    const int min_support = std::min<int>(options.min_inliers, static_cast<int>(src.size()));
    // The refit is part of robust estimation: `none` stays the plain solve (and its polish).
    if (options.method != RobustMethod::kNone && options.refit_iterations > 0 &&
        result.num_inliers >= 4) {
      std::string note;
      const Eigen::Matrix3d H_refit =
          RefitFromNoiseScale(src, dst, options, result.H_dst_from_src, &note);
      std::vector<char> refit_mask;
      const int refit_inliers =
          RecomputeMask(H_refit, src, dst, options.inlier_threshold_px, &refit_mask);
      // The refit weighs points against a threshold below inlier_threshold_px, so its model
      // can, in principle, hold fewer points within inlier_threshold_px than the polished one;
      // it must never turn an accepted model into kNoConsensus, so it is dropped then.
      if (refit_inliers >= min_support) {
        result.H_dst_from_src = H_refit;
        result.inlier_mask = std::move(refit_mask);
        result.num_inliers = refit_inliers;
        SelectInliers(src, dst, result.inlier_mask, &src_in, &dst_in);
      } else {
        note += "; dropped: " + std::to_string(refit_inliers) + " inliers left, " +
                std::to_string(min_support) + " required";
      }
      result.notes.push_back(std::move(note));
    }
    result.guard = CheckPlausibleWarp(result.H_dst_from_src, src_in, options.image1, options.guard);
    if (result.num_inliers < min_support) {
      result.status = Status::kNoConsensus;
      result.message = "no consensus: the best model has only " +
                       std::to_string(result.num_inliers) + " inliers (at least " +
                       std::to_string(min_support) + " required)";
    } else if (!result.guard.accepted) {
      result.status = Status::kImplausibleWarp;
      result.message = "implausible warp rejected: " + result.guard.reason;
    }
  } else {
    result.inlier_mask.assign(src.size(), 0);
    result.num_inliers = 0;
  }
  result.time_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace convexstitch
