#include "stitching/compose/exposure_compensator.h"

#include <cstddef>

namespace convexstitch::internal::compose {
namespace {

class NoExposureCompensator final : public ExposureCompensator {
 public:
  std::vector<std::vector<double>> Gains(const std::vector<SeamImage>& seams,
                                         int channels) const override {
    return std::vector<std::vector<double>>(
        seams.size(), std::vector<double>(static_cast<std::size_t>(channels), 1.0));
  }
};

}  // namespace

std::unique_ptr<ExposureCompensator> MakeNoExposureCompensator() {
  return std::make_unique<NoExposureCompensator>();
}

std::unique_ptr<ExposureCompensator> MakeExposureCompensator(const ComposeOptions& options) {
  if (!options.gain_compensation) return MakeNoExposureCompensator();
  return MakeGainCompensator(options.gain_sigma_noise, options.gain_sigma_gain);
}

}  // namespace convexstitch::internal::compose
