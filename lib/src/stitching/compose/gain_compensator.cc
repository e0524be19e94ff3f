// Brown & Lowe's gain compensation (ComposeOptions::gain_compensation).
#include <Eigen/Dense>
#include <cstddef>

#include "stitching/compose/exposure_compensator.h"

namespace convexstitch::internal::compose {
namespace {

// Brown & Lowe (2007), Sec. 6: per channel, minimize over the gains g
//   e = 1/2 sum_{i != j} N_ij [ (g_i I_ij - g_j I_ji)^2 / sigma_N^2 + (1 - g_i)^2 / sigma_g^2 ]
// where N_ij counts the overlap cells of images i and j and I_ij is image i's mean there.
// Setting the gradient to zero gives a linear system in g. Images without overlap keep g = 1.
std::vector<std::vector<double>> EstimateGains(const std::vector<SeamImage>& seams,
                                               int channels,
                                               double sigma_noise,
                                               double sigma_gain) {
  const int n = static_cast<int>(seams.size());
  const double alpha = 1.0 / (sigma_noise * sigma_noise);
  const double beta = 1.0 / (sigma_gain * sigma_gain);
  std::vector<std::vector<double>> gains(
      static_cast<std::size_t>(n), std::vector<double>(static_cast<std::size_t>(channels), 1.0));
  if (n < 2) return gains;
  // Overlap statistics of every pair, all channels at once.
  Eigen::MatrixXd overlap_cells = Eigen::MatrixXd::Zero(n, n);
  std::vector<Eigen::MatrixXd> mean(static_cast<std::size_t>(channels),
                                    Eigen::MatrixXd::Zero(n, n));
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const SeamImage& a = seams[static_cast<std::size_t>(i)];
      const SeamImage& b = seams[static_cast<std::size_t>(j)];
      const cv::Rect both = a.cells & b.cells;
      if (both.empty()) continue;
      long long count = 0;
      std::vector<double> sum_a(static_cast<std::size_t>(channels), 0.0), sum_b = sum_a;
      for (int y = both.y; y < both.y + both.height; ++y) {
        for (int x = both.x; x < both.x + both.width; ++x) {
          const std::size_t ca =
              static_cast<std::size_t>(y - a.cells.y) * a.cells.width + (x - a.cells.x);
          const std::size_t cb =
              static_cast<std::size_t>(y - b.cells.y) * b.cells.width + (x - b.cells.x);
          if (!a.full[ca] || !b.full[cb]) continue;
          ++count;
          for (int k = 0; k < channels; ++k) {
            sum_a[static_cast<std::size_t>(k)] += a.mean[ca * channels + k];
            sum_b[static_cast<std::size_t>(k)] += b.mean[cb * channels + k];
          }
        }
      }
      if (count == 0) continue;
      const double cells = static_cast<double>(count);
      overlap_cells(i, j) = overlap_cells(j, i) = cells;
      for (int k = 0; k < channels; ++k) {
        mean[static_cast<std::size_t>(k)](i, j) = sum_a[static_cast<std::size_t>(k)] / cells;
        mean[static_cast<std::size_t>(k)](j, i) = sum_b[static_cast<std::size_t>(k)] / cells;
      }
    }
  }
  for (int k = 0; k < channels; ++k) {
    const Eigen::MatrixXd& I = mean[static_cast<std::size_t>(k)];
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        const double N = overlap_cells(i, j);
        if (i == j || N == 0.0) continue;
        // d e / d g_i collects the (i, j) and the (j, i) data terms: hence the factor 2.
        A(i, i) += N * (2.0 * alpha * I(i, j) * I(i, j) + beta);
        A(i, j) -= N * 2.0 * alpha * I(i, j) * I(j, i);
        b(i) += N * beta;
      }
      if (A(i, i) == 0.0) {  // No overlap: g_i = 1.
        A(i, i) = 1.0;
        b(i) = 1.0;
      }
    }
    const Eigen::VectorXd g = A.ldlt().solve(b);
    const bool usable = g.allFinite() && (g.array() > 0.0).all();
    for (int i = 0; i < n; ++i) {
      gains[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)] = usable ? g(i) : 1.0;
    }
  }
  return gains;
}

class GainCompensator final : public ExposureCompensator {
 public:
  GainCompensator(double sigma_noise, double sigma_gain)
      : sigma_noise_(sigma_noise), sigma_gain_(sigma_gain) {}
  std::vector<std::vector<double>> Gains(const std::vector<SeamImage>& seams,
                                         int channels) const override {
    return EstimateGains(seams, channels, sigma_noise_, sigma_gain_);
  }

 private:
  double sigma_noise_, sigma_gain_;
};

}  // namespace

std::unique_ptr<ExposureCompensator> MakeGainCompensator(double sigma_noise, double sigma_gain) {
  return std::make_unique<GainCompensator>(sigma_noise, sigma_gain);
}

}  // namespace convexstitch::internal::compose
