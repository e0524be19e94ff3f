// Checks of Hugin projects (.pto) against ground truth, shared by the library's export test
// (tests/stitching/hugin_test.cc) and the `pto` command's (tests/app/pto_cli_test.cc): the
// angles of the i lines, nona's rendering, and whether rendered layers agree.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "convexstitch/io/image.h"
#include "convexstitch/stitching/hugin.h"

namespace convexstitch::test {

// True if Hugin's renderer nona (Debian hugin-tools, scripts/setup.sh) is on PATH; tests that
// need it GTEST_SKIP otherwise.
bool NonaAvailable();

// Hugin's angles of every i line of a .pto text, in order.
std::vector<HuginAngles> ParseImageAngles(const std::string& pto);

// The numeric fields of each line of `pto` that starts with `kind` and a space ('i', 'c'), in
// file order, keyed by their first letter ("y12.5" -> 'y': 12.5); fields whose value is not a
// number (n"path", Eev0, TrX0) are left out.
std::vector<std::map<char, double>> ParsePtoLineFields(const std::string& pto, char kind);

// Renders the .pto file `pto` with `nona -m TIFF_m -o PREFIX` and loads the layers
// PREFIX0000.tif ... (RGBA), one per image; empty (with a gtest failure) if nona fails or a
// layer is missing or has no alpha.
std::vector<Image> RenderWithNona(const std::filesystem::path& pto,
                                  const std::string& prefix,
                                  int num_images);

// Median distance between the positions of SIFT features of `a` matched to those of `b` (both
// RGBA in the same canvas frame), over the common full-alpha region (`common_alpha`) or each
// one's own; -1 with too few matches.
double MedianFeatureOffsetPx(const Image& a, const Image& b, bool common_alpha);

// The rotation angle of R, degrees.
double AngleDeg(const Eigen::Matrix3d& R);

// The largest error (degrees) over all pairs (i, j) of the relative rotation of the cameras of
// `angles` (RotationFromHuginAngles) against the truth's, R_camera_from_world[j] *
// R_camera_from_world[i]^T (one per image, in the same order).
double MaxRelativeRotationErrorDeg(const std::vector<HuginAngles>& angles,
                                   const std::vector<Eigen::Matrix3d>& R_camera_from_world);

// Expects each layer to agree with the next in their common full-alpha region: a median SIFT
// feature offset (MedianFeatureOffsetPx) of at most max_offset_px.
void ExpectNeighbouringLayersAgree(const std::vector<Image>& layers, double max_offset_px);

}  // namespace convexstitch::test
