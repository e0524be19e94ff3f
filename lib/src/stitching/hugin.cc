#include "convexstitch/stitching/hugin.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <locale>
#include <numbers>
#include <sstream>

namespace convexstitch {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

// Hugin's projection numbers ("f" of the p line).
int HuginProjection(ProjectionKind kind) {
  switch (kind) {
    case ProjectionKind::kPlane:
      return 0;
    case ProjectionKind::kCylindrical:
      return 1;
    case ProjectionKind::kSpherical:
      return 2;
  }
  return 2;
}

// Why the inputs cannot be exported ("" = they can).
std::string CheckInputs(const PanoramaMapping& mapping,
                        const CanvasBounds& canvas,
                        const std::vector<std::string>& image_paths,
                        const std::vector<PairMatches>& pairs) {
  if (mapping.model != MotionModel::kRotation) {
    return "Hugin export needs the rotation model (this panorama is planar: use --model "
           "rotation)";
  }
  const size_t n = mapping.cameras.size();
  if (n == 0 || mapping.image_sizes.size() != n || image_paths.size() != n) {
    return "Hugin export needs one camera, size and path per image (got " + std::to_string(n) +
           ", " + std::to_string(mapping.image_sizes.size()) + ", " +
           std::to_string(image_paths.size()) + ")";
  }
  if (canvas.width_px <= 0 || canvas.height_px <= 0 || !(mapping.scale > 0.0)) {
    return "Hugin export needs a non-empty canvas and a positive scale";
  }
  for (size_t k = 0; k < n; ++k) {
    if (!(mapping.cameras[k].focal_px > 0.0) || mapping.image_sizes[k].width_px <= 0) {
      return "image " + std::to_string(k) + " has no positive focal length or size";
    }
  }
  for (const PairMatches& pair : pairs) {
    if (pair.image_a < 0 || pair.image_b < 0 || pair.image_a >= static_cast<int>(n) ||
        pair.image_b >= static_cast<int>(n) || pair.inliers_a.size() != pair.inliers_b.size()) {
      return "a pair (" + std::to_string(pair.image_a) + ", " + std::to_string(pair.image_b) +
             ") is out of range or has inlier lists of different sizes";
    }
  }
  return "";
}

// The p line. The canvas is the crop S of a panorama of odd width W = 2 M + 1 and height
// H = 2 N + 1 whose centre pixel (M, N) is the surface origin (the reference direction, where
// Hugin's yaw and pitch are 0): canvas pixel (u, v) at surface (x0 + u, y0 + v) is panorama
// pixel (M + x0 + u, N + y0 + v), so nona's pixels are the compositor's.
void WritePanoramaLine(const PanoramaMapping& mapping, const CanvasBounds& c, std::ostream& os) {
  const long long x0 = std::llround(c.x0), y0 = std::llround(c.y0);
  const long long m = std::max(std::llabs(x0), std::llabs(x0 + c.width_px - 1));
  const long long nh = std::max(std::llabs(y0), std::llabs(y0 + c.height_px - 1));
  const double width = static_cast<double>(2 * m + 1);
  // Hugin's hfov of the full width at our surface scale: rectilinear W / 2 = f tan(v / 2),
  // cylindrical and equirectangular W = v scale.
  const double hfov_rad = mapping.projection == ProjectionKind::kPlane
                              ? 2.0 * std::atan(width / (2.0 * mapping.scale))
                              : width / mapping.scale;
  os << "p f" << HuginProjection(mapping.projection) << " w" << 2 * m + 1 << " h" << 2 * nh + 1
     << " v" << hfov_rad * kDegPerRad << " E0 R0 S" << m + x0 << "," << m + x0 + c.width_px << ","
     << nh + y0 << "," << nh + y0 + c.height_px << " n\"TIFF_m c:LZW\"\n";
  os << "m i0\n";
}

// One i line: a rectilinear image with Hugin's angles, its hfov from the focal length and the
// principal point's offset from the image centre (d, e).
void WriteImageLine(const ImageCamera& camera,
                    const ImageSize& size,
                    const std::string& path,
                    std::ostream& os) {
  const HuginAngles a = HuginAnglesFromRotation(camera.R_camera_from_ref);
  const double hfov_deg = 2.0 * std::atan(size.width_px / (2.0 * camera.focal_px)) * kDegPerRad;
  const double d = camera.principal_point_px.x() - (size.width_px - 1) / 2.0;
  const double e = camera.principal_point_px.y() - (size.height_px - 1) / 2.0;
  os << "i w" << size.width_px << " h" << size.height_px << " f0 v" << hfov_deg
     << " Ra0 Rb0 Rc0 Rd0 Re0 Eev0 Er1 Eb1 r" << a.roll_deg << " p" << a.pitch_deg << " y"
     << a.yaw_deg << " TrX0 TrY0 TrZ0 Tpy0 Tpp0 j0 a0 b0 c0 d" << d << " e" << e
     << " g0 t0 Va1 Vb0 Vc0 Vd0 Vx0 Vy0 Vm5 n\"" << path << "\"\n";
}

// The c lines of one pair: at most `max_points` inliers, evenly spaced over the list.
int WriteControlPoints(const PairMatches& pair, int max_points, std::ostream& os) {
  const size_t count = pair.inliers_a.size();
  const size_t used = std::min(count, static_cast<size_t>(max_points));
  for (size_t k = 0; k < used; ++k) {
    const size_t i = k * count / used;
    os << "c n" << pair.image_a << " N" << pair.image_b << " x" << pair.inliers_a[i].x() << " y"
       << pair.inliers_a[i].y() << " X" << pair.inliers_b[i].x() << " Y" << pair.inliers_b[i].y()
       << " t0\n";
  }
  return static_cast<int>(used);
}

}  // namespace

bool HuginProjectOptions::Validate(std::string* why) const {
  if (max_control_points_per_pair <= 0) {
    if (why) *why = "max_control_points_per_pair must be > 0";
    return false;
  }
  return true;
}

HuginAngles HuginAnglesFromRotation(const Eigen::Matrix3d& R_camera_from_ref) {
  // M = R_ref_from_camera = Ry(yaw) Rx(pitch) Rz(roll); its third column is the viewing
  // direction (sin y cos p, -sin p, cos y cos p).
  const Eigen::Matrix3d M = R_camera_from_ref.transpose();
  HuginAngles a;
  const double yaw = std::atan2(M(0, 2), M(2, 2));
  const double pitch = std::asin(std::clamp(-M(1, 2), -1.0, 1.0));
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()).inverse() *
                             Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).inverse() * M;
  a.yaw_deg = yaw * kDegPerRad;
  a.pitch_deg = pitch * kDegPerRad;
  a.roll_deg = std::atan2(Rz(1, 0), Rz(0, 0)) * kDegPerRad;
  return a;
}

Eigen::Matrix3d RotationFromHuginAngles(const HuginAngles& angles) {
  const Eigen::Matrix3d M =
      (Eigen::AngleAxisd(angles.yaw_deg / kDegPerRad, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(angles.pitch_deg / kDegPerRad, Eigen::Vector3d::UnitX()) *
       Eigen::AngleAxisd(angles.roll_deg / kDegPerRad, Eigen::Vector3d::UnitZ()))
          .toRotationMatrix();
  return M.transpose();
}

HuginProjectResult WriteHuginProject(const PanoramaMapping& mapping,
                                     const CanvasBounds& canvas,
                                     const std::vector<std::string>& image_paths,
                                     const std::vector<PairMatches>& pairs,
                                     const HuginProjectOptions& options) {
  HuginProjectResult result;
  std::string why;
  if (!options.Validate(&why)) {
    result.status = Status::kInvalidOptions;
    result.message = why;
    return result;
  }
  why = CheckInputs(mapping, canvas, image_paths, pairs);
  if (!why.empty()) {
    result.message = why;
    return result;
  }
  // The classic locale and a fixed precision: the same text on every machine and run.
  std::ostringstream os;
  os.imbue(std::locale::classic());
  os << std::setprecision(12);
  os << "# hugin project file\n#hugin_ptoversion 2\n# written by convexstitch\n";
  WritePanoramaLine(mapping, canvas, os);
  for (size_t k = 0; k < mapping.cameras.size(); ++k) {
    WriteImageLine(mapping.cameras[k], mapping.image_sizes[k], image_paths[k], os);
  }
  for (const PairMatches& pair : pairs) {
    result.num_control_points += WriteControlPoints(pair, options.max_control_points_per_pair, os);
  }
  result.pto = os.str();
  result.status = Status::kOk;
  result.message = "ok";
  return result;
}

}  // namespace convexstitch
