// Exposure compensators (not installed). A compensator estimates per-image, per-channel gains
// from the seam-resolution images (before the seams, as in cv::Stitcher); the tiles apply
// them while warping (SampleRegion scales the samples once, together with the conversion of
// integer codes, so that the compensation costs no pass of its own). A new compensator is one
// file with its Make...Compensator and one line in MakeExposureCompensator.
#pragma once

#include <memory>
#include <vector>

#include "stitching/compose/tile.h"

namespace convexstitch::internal::compose {

class ExposureCompensator {
 public:
  virtual ~ExposureCompensator() = default;
  // Per image of `seams`, per colour channel (`channels`): the gain (ComposeResult::gains).
  virtual std::vector<std::vector<double>> Gains(const std::vector<SeamImage>& seams,
                                                 int channels) const = 0;
};

// Brown & Lowe's gains (ComposeOptions::gain_sigma_noise, gain_sigma_gain).
std::unique_ptr<ExposureCompensator> MakeGainCompensator(double sigma_noise, double sigma_gain);
// All gains 1 (ComposeOptions::gain_compensation = false).
std::unique_ptr<ExposureCompensator> MakeNoExposureCompensator();
std::unique_ptr<ExposureCompensator> MakeExposureCompensator(const ComposeOptions& options);

}  // namespace convexstitch::internal::compose
