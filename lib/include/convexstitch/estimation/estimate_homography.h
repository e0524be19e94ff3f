// The product's pairwise homography estimator: one call, robust, polished and guarded.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "convexstitch/estimation/gnc.h"
#include "convexstitch/estimation/guard.h"
#include "convexstitch/estimation/lo_ransac.h"
#include "convexstitch/estimation/metrics.h"
#include "convexstitch/estimation/refine.h"
#include "convexstitch/estimation/robust_result.h"

namespace convexstitch {

enum class RobustMethod {
  kNone,        // The linear solver on all correspondences.
  kMEstimator,  // GNC M-estimator + ConvexDLT (default; Sec. 6.2-6.3 of the paper).
  kLoRansac,    // LO-RANSAC with the ConvexDLT local solver.
};

// "none", "mestimator", "lo-ransac".
std::string_view RobustMethodToString(RobustMethod method);
// Parses the names above; returns false for anything else.
bool RobustMethodFromString(std::string_view name, RobustMethod* method);

// Weights of the final refit (HomographyEstimationOptions::refit_*), r = forward transfer
// error, t = the refit threshold.
enum class RefitWeighting {
  kHard,            // 1 for r <= t, else 0.
  kSigmaConsensus,  // SigmaConsensusWeight(r, t) (MAGSAC++, marginalized over sigma <= t / k).
  kTukey,           // Tukey's biweight (1 - (r / t)^2)^2 for r < t, else 0.
};
// "hard", "sigma-consensus", "tukey".
std::string_view RefitWeightingToString(RefitWeighting weighting);
// Parses the names above; returns false for anything else.
bool RefitWeightingFromString(std::string_view name, RefitWeighting* weighting);

struct HomographyEstimationOptions {
  RobustMethod method = RobustMethod::kMEstimator;
  // kMEstimator only: start GNC from the inliers of a short LO-RANSAC (the ICIP 2019
  // prior-weight initialization). Started from all matches (lambda_max, H0 from every match)
  // GNC converges to a wrong model when fewer than about a third of the matches are inliers;
  // the seeded start survives those pairs. When false, GNC starts from all matches.
  bool seed_gnc_with_lo_ransac = true;
  // Iteration cap of the seeding LO-RANSAC (the rest of lo_ransac applies). 2500 = the
  // paper's cap: with 500, pairs near 21% inliers (Oxford wall 1-6) were seeded from a wrong
  // model in 2 of 10 seeds (docs/benchmarks.md); adaptive stopping keeps easy pairs fast.
  int seed_max_iterations = 2500;
  // With a quality (see EstimateHomography) the seed uses lo_ransac.prosac's cap and
  // confidence instead of seed_max_iterations / lo_ransac.confidence.
  // Reject minimal samples of the seeding LO-RANSAC by the signed-area test (Eq. 9): about
  // 3.5x fewer solves at high noise. Safe here because GNC and the guard follow.
  bool seed_signed_area_test = true;
  // Local solver (LO steps and final re-fit) of the seeding LO-RANSAC, replacing
  // lo_ransac.lo_solver for the seed only. The seed only supplies GNC's prior weights (its
  // inliers) and starting model, which GNC then re-solves with gnc.solver: the DLT gave the
  // same accuracy on the Oxford pairs as ConvexDLT (docs/benchmarks.md) and skips an ellipse
  // fit (a convex hull) per LO step, the largest single cost of the seed.
  LinearSolver seed_lo_solver = LinearSolver::kDlt;
  LoRansacOptions lo_ransac = {};
  GncOptions gnc = {};
  // kMEstimator only: after GNC, sigma_consensus_iterations IRLS steps with the sigma-consensus++
  // weights (MAGSAC++, SigmaConsensusWeight at sigma_consensus_threshold_px) and the GNC's
  // linear solver (ConvexDLT by default), before the polish. Kept only if every solve succeeds,
  // the support at inlier_threshold_px does not drop and the guard accepts it. Off by default:
  // it did not win on the benchmarks (docs/benchmarks.md, "sigma-consensus++").
  bool sigma_consensus = false;
  int sigma_consensus_iterations = 3;         // >= 1.
  double sigma_consensus_threshold_px = 5.0;  // tau = k sigma_max; finite and > 0.
  // Final accuracy: Levenberg-Marquardt on the forward transfer error over the final inliers,
  // kept only if it lowers their cost and passes the guard; the mask is then recomputed.
  bool polish = true;
  RefineOptions polish_options = {};
  // Final refit, after the polish: refit_iterations rounds of {estimate the noise scale of the
  // current inliers, weigh every point by its forward transfer error r_i against a threshold
  // scaled from it, LM on the weighted forward transfer error (Eq. 4, polish_options)}.
  // sigma_hat = median(r_i) / sqrt(2 ln 2) over the r_i <= inlier_threshold_px (the median of
  // the norm of a 2-D Gaussian error, Rayleigh); the threshold is t = clamp(refit_noise_scale *
  // sigma_hat, refit_min_threshold_px, inlier_threshold_px); the weights are refit_weighting's.
  // A round stops the refit when LM fails, the guard rejects its model or fewer than
  // min_inliers points have r_i <= t. The reported mask stays at inlier_threshold_px.
  // Robust methods only (not kNone). 0 = off (the polished model is returned).
  // Default: one round, gated by refit_only_with_excess_tail. On real matches with
  // near-inliers (true matches 3-10 px off, the failure mode of the Oxford pairs with added
  // outliers) one round lowers the median corner error (30 % inliers with quality: 1.40 -> 1.16
  // px); on pure Gaussian noise the weights down-weight inliers at 1-2 sigma and cost accuracy
  // (a 300-point scene at 1 px noise and 40 % outliers: 1.27 px RMS over the frame, ungated),
  // which the gate avoids: it refits only where the residuals have more tail than Gaussian
  // noise (docs/benchmarks.md, "final refit"). t = clamp(3 sigma_hat, 3 px, 5 px),
  // sigma-consensus++ weights: the variant that won there.
  int refit_iterations = 1;             // >= 0.
  double refit_noise_scale = 3.0;       // k, finite and > 0.
  double refit_min_threshold_px = 3.0;  // finite, > 0 and <= inlier_threshold_px.
  RefitWeighting refit_weighting = RefitWeighting::kSigmaConsensus;
  // Refit only where the inliers have near-inliers: a round runs only if more of the r_i <=
  // inlier_threshold_px lie in (t, inlier_threshold_px] than Gaussian noise of scale sigma_hat
  // explains (a 3-sigma binomial bound on the count of a Rayleigh tail, docs/algorithms.md),
  // so that inliers with pure Gaussian noise keep the polished least-squares model.
  bool refit_only_with_excess_tail = true;
  // Inlier threshold of the returned mask (forward transfer error, pixels). Overrides the
  // estimators' own final thresholds so that every method reports the same kind of mask.
  double inlier_threshold_px = 5.0;
  // Minimum support: a model with fewer than min(min_inliers, number of correspondences)
  // inliers is kNoConsensus. Any 4-point model fits its own sample, so random matches always
  // yield a "model" with a handful of inliers; this turns that into an honest failure.
  int min_inliers = 8;
  // Size of image 1; enables the frame checks of the guard.
  std::optional<ImageSize> image1 = {};
  WarpGuardOptions guard = {};

  bool Validate(std::string* why) const;
};

// Estimates x_dst ~ H x_src robustly. Every returned H passed the implausible-warp guard: when
// the guard rejects, status is kImplausibleWarp, result.guard says which checks failed, and
// H_dst_from_src still holds the rejected model for diagnosis.
// `quality`: empty, or one value per correspondence, lower = better (Lowe's ratio); given, the
// LO-RANSAC (seed or method) samples by PROSAC with SPRT (EstimateHomographyLoRansac).
RobustHomographyResult EstimateHomography(std::span<const Point2> src,
                                          std::span<const Point2> dst,
                                          const HomographyEstimationOptions& options = {},
                                          std::span<const double> quality = {});

}  // namespace convexstitch
