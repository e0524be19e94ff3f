// Image comparison for regression tests of mosaics (OpenImageIO's idiff rules: failthresh,
// failpercent, hardfail, and the warn tier warnthresh, warnpercent).
#pragma once

#include <string>

#include "convexstitch/core/status.h"
#include "convexstitch/io/image.h"

namespace convexstitch {

struct CompareOptions {
  // A sample differs when |a - b| > fail_threshold (values of integer files are in [0, 1]).
  double fail_threshold = 1e-6;
  // The images agree if at most this percentage of samples differ ...
  double fail_percent = 0.0;
  // ... and no sample differs by more than this (infinity = no hard limit).
  double hard_fail = 1e30;
  // The warn tier, checked only when the images agree: they agree with a warning when more
  // than warn_percent of the samples differ by more than warn_threshold. The default threshold
  // (1e30) never warns, so the tier is off unless a threshold is set (idiff's --warn T
  // --warnpercent P).
  double warn_threshold = 1e30;
  double warn_percent = 0.0;
  bool Validate(std::string* why) const;
};

struct CompareResult {
  Status status = Status::kInvalidInput;
  std::string message = "CompareImages() was not called.";
  bool same_size = false;   // Width, height and channel count equal.
  bool agree = false;       // Within the thresholds (false when sizes differ).
  bool warn = false;        // Agree, but past the warn tier (never when !agree).
  double mean_error = 0.0;  // Mean |a - b| over all samples.
  double max_error = 0.0;
  double rms_error = 0.0;
  double psnr_db = 0.0;       // 20 log10(1 / rms); +inf for identical images.
  long long num_failing = 0;  // Samples over fail_threshold.
  double failing_percent = 0.0;
  long long num_warning = 0;  // Samples over warn_threshold.
  double warning_percent = 0.0;
  int max_error_x = 0, max_error_y = 0, max_error_channel = 0;
  bool ok() const { return status == Status::kOk; }
};

// Compares two images sample by sample (OIIO ImageBufAlgo::compare).
CompareResult CompareImages(const Image& a, const Image& b, const CompareOptions& options = {});

// The absolute difference |a - b| (for --diff outputs); sizes must match (else throws).
Image AbsoluteDifference(const Image& a, const Image& b);

}  // namespace convexstitch
