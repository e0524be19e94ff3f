// Export of a rotation-model panorama as a Hugin project (.pto), so that Hugin opens it aligned
// and its renderer nona renders it again (e.g. after a user fixes it by hand).
#pragma once

#include <string>
#include <vector>

#include "convexstitch/core/status.h"
#include "convexstitch/stitching/alignment.h"
#include "convexstitch/stitching/camera.h"
#include "convexstitch/stitching/compose.h"

namespace convexstitch {

struct HuginProjectOptions {
  // At most this many control points ("c" lines) per pair, evenly spaced over the pair's
  // inliers (deterministic): Hugin's optimizer needs a few dozen per pair, not thousands. > 0.
  int max_control_points_per_pair = 50;
  // False, with the reason in *why, for max_control_points_per_pair <= 0.
  bool Validate(std::string* why) const;
};

struct HuginProjectResult {
  Status status = Status::kInvalidInput;
  std::string message = "WriteHuginProject() was not called.";
  std::string pto;  // The project's text (when ok()).
  int num_control_points = 0;
  bool ok() const { return status == Status::kOk; }
};

// The Hugin project of one panorama of the rotation model:
//   p: f0 / f1 / f2 for the plane / cylindrical / spherical projection; the canvas is a crop
//      ("S" left,right,top,bottom) of a panorama of width W centred on the reference direction,
//      with v = W / mapping.scale in degrees, so that nona's pixels are ours.
//   i: one per image, rectilinear (f0), v from focal_px and the width, y / p / r in degrees
//      (Hugin's convention, docs/algorithms.md "Hugin export"), n"image_paths[k]".
//   c: control points from the pairs' inliers (at most options.max_control_points_per_pair each).
// `mapping.cameras`, `mapping.image_sizes` and `image_paths` are in the same order; the pairs'
// image_a / image_b index that order (PairMatches of MatchPairs carry input indices: map them
// to the panorama's order first). Statuses: kInvalidOptions; kInvalidInput for a planar
// mapping ("Hugin export needs the rotation model ..."), sizes that disagree, an empty canvas,
// a non-positive focal or a pair index out of range.
HuginProjectResult WriteHuginProject(const PanoramaMapping& mapping,
                                     const CanvasBounds& canvas,
                                     const std::vector<std::string>& image_paths,
                                     const std::vector<PairMatches>& pairs,
                                     const HuginProjectOptions& options = {});

// Hugin's yaw, pitch and roll (degrees) of a camera: R_camera_from_ref^T =
// Ry(yaw) Rx(pitch) Rz(roll) in the reference frame (x right, y down, z forward) with
// Ry(a) = [c 0 s; 0 1 0; -s 0 c], Rx(a) = [1 0 0; 0 c -s; 0 s c], Rz(a) = [c -s 0; s c 0; 0 0 1]:
// yaw > 0 turns right, pitch > 0 looks up, roll > 0 turns the image clockwise.
struct HuginAngles {
  double yaw_deg = 0.0, pitch_deg = 0.0, roll_deg = 0.0;
};
HuginAngles HuginAnglesFromRotation(const Eigen::Matrix3d& R_camera_from_ref);
Eigen::Matrix3d RotationFromHuginAngles(const HuginAngles& angles);  // R_camera_from_ref.

}  // namespace convexstitch
