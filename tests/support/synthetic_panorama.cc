#include "support/synthetic_panorama.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <cmath>
#include <optional>

#include "convexstitch/core/rng.h"

namespace convexstitch::test {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Smoothly interpolated lattice noise in [0, 1] with a given cell size.
class ValueNoise {
 public:
  ValueNoise(int cells_x, int cells_y, Rng* rng) : nx_(cells_x + 2), ny_(cells_y + 2) {
    values_.resize(static_cast<size_t>(nx_) * ny_);
    for (double& v : values_) v = rng->UniformDouble();
  }
  double At(double u, double v) const {  // u, v in cell units.
    const int i = static_cast<int>(std::floor(u)), j = static_cast<int>(std::floor(v));
    const double fu = u - i, fv = v - j;
    const double su = fu * fu * (3 - 2 * fu), sv = fv * fv * (3 - 2 * fv);
    const auto val = [&](int a, int b) {
      a = std::clamp(a, 0, nx_ - 1);
      b = std::clamp(b, 0, ny_ - 1);
      return values_[static_cast<size_t>(b) * nx_ + a];
    };
    const double top = val(i, j) * (1 - su) + val(i + 1, j) * su;
    const double bottom = val(i, j + 1) * (1 - su) + val(i + 1, j + 1) * su;
    return top * (1 - sv) + bottom * sv;
  }

 private:
  int nx_, ny_;
  std::vector<double> values_;
};

Eigen::Matrix3d Translation(double tx, double ty) {
  Eigen::Matrix3d T = Eigen::Matrix3d::Identity();
  T(0, 2) = tx;
  T(1, 2) = ty;
  return T;
}

}  // namespace

float SampleBilinear(const Image& image, double x, double y, int c) {
  if (!(x >= 0.0 && y >= 0.0 && x <= image.width_px - 1.0 && y <= image.height_px - 1.0)) {
    return 0.0f;
  }
  const int x0 = std::min(static_cast<int>(x), image.width_px - 2 < 0 ? 0 : image.width_px - 2);
  const int y0 = std::min(static_cast<int>(y), image.height_px - 2 < 0 ? 0 : image.height_px - 2);
  const double fx = x - x0, fy = y - y0;
  const auto at = [&](int xx, int yy) {
    return double(image.at(std::min(xx, image.width_px - 1), std::min(yy, image.height_px - 1), c));
  };
  return static_cast<float>((at(x0, y0) * (1 - fx) + at(x0 + 1, y0) * fx) * (1 - fy) +
                            (at(x0, y0 + 1) * (1 - fx) + at(x0 + 1, y0 + 1) * fx) * fy);
}

Image MakeTexture(int width_px, int height_px, std::uint64_t seed) {
  Rng rng(seed);
  Image image = Image::Zeros(width_px, height_px, 3, PixelFormat::kUInt8);
  // Three octaves of value noise per channel.
  std::vector<ValueNoise> noise;
  for (int c = 0; c < 3; ++c) {
    for (int octave = 0; octave < 3; ++octave) {
      const int cell = 64 >> octave;
      noise.emplace_back(width_px / cell + 1, height_px / cell + 1, &rng);
    }
  }
  for (int y = 0; y < height_px; ++y) {
    for (int x = 0; x < width_px; ++x) {
      for (int c = 0; c < 3; ++c) {
        double v = 0.0, amplitude = 0.5;
        for (int octave = 0; octave < 3; ++octave) {
          const int cell = 64 >> octave;
          v += amplitude * noise[c * 3 + octave].At(double(x) / cell, double(y) / cell);
          amplitude *= 0.5;
        }
        image.at(x, y, c) = static_cast<float>(0.15 + 0.7 * v / 0.875);
      }
    }
  }
  // Sharp-edged shapes give SIFT well-localized corners and blobs at many scales.
  const int num_shapes = width_px * height_px / 2500;
  for (int s = 0; s < num_shapes; ++s) {
    const double cx = rng.Uniform(0, width_px), cy = rng.Uniform(0, height_px);
    const double r = rng.Uniform(3, 28);
    const bool disc = rng.UniformInt(2) == 0;
    const float color[3] = {static_cast<float>(rng.UniformDouble()),
                            static_cast<float>(rng.UniformDouble()),
                            static_cast<float>(rng.UniformDouble())};
    for (int y = std::max(0, int(cy - r)); y < std::min(height_px, int(cy + r) + 1); ++y) {
      for (int x = std::max(0, int(cx - r)); x < std::min(width_px, int(cx + r) + 1); ++x) {
        const bool inside = disc ? std::hypot(x - cx, y - cy) <= r
                                 : std::abs(x - cx) <= r && std::abs(y - cy) <= 0.6 * r;
        if (!inside) continue;
        for (int c = 0; c < 3; ++c) image.at(x, y, c) = color[c];
      }
    }
  }
  // Quantize to 8 bits, as a real 8-bit file would be.
  for (float& v : image.pixels) v = std::round(std::clamp(v, 0.0f, 1.0f) * 255.0f) / 255.0f;
  return image;
}

PlanarViews MakePlanarViews(
    int num_views, int width_px, int height_px, double overlap, std::uint64_t seed) {
  Rng rng(seed);
  const double step = width_px * (1.0 - overlap);
  const int world_w = static_cast<int>(step * (num_views - 1) + width_px * 1.4);
  const int world_h = static_cast<int>(height_px * 1.4);
  PlanarViews out;
  out.world = MakeTexture(world_w, world_h, DeriveSeed(seed, 1));
  for (int i = 0; i < num_views; ++i) {
    // A mild perspective view: rotate about the view centre, then perturb the projective row.
    const double angle = rng.Uniform(-4, 4) * kPi / 180.0;
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    R.topLeftCorner<2, 2>() = Eigen::Rotation2Dd(angle).toRotationMatrix();
    Eigen::Matrix3d P = Eigen::Matrix3d::Identity();
    P(2, 0) = rng.Uniform(-1, 1) * 0.08 / width_px;
    P(2, 1) = rng.Uniform(-1, 1) * 0.08 / height_px;
    const Eigen::Matrix3d C = Translation(-0.5 * width_px, -0.5 * height_px);
    const double ox = 0.2 * width_px + step * i + 0.5 * width_px;
    const double oy = 0.2 * height_px + 0.5 * height_px + rng.Uniform(-0.05, 0.05) * height_px;
    Eigen::Matrix3d H = Translation(ox, oy) * R * P * C;
    H /= H(2, 2);
    out.H_world_from_view.push_back(H);
    Image view = Image::Zeros(width_px, height_px, 3, PixelFormat::kUInt8);
    for (int y = 0; y < height_px; ++y) {
      for (int x = 0; x < width_px; ++x) {
        const Eigen::Vector3d w = H * Eigen::Vector3d(x, y, 1.0);
        for (int c = 0; c < 3; ++c) {
          view.at(x, y, c) = SampleBilinear(out.world, w.x() / w.z(), w.y() / w.z(), c);
        }
      }
    }
    out.views.push_back(std::move(view));
  }
  return out;
}

float SampleTextureAlongRay(const RotationViews& views, const Eigen::Vector3d& d, int c) {
  const double lon = std::atan2(d.x(), d.z()) * 180.0 / kPi;
  const double lat = std::asin(d.y() / d.norm()) * 180.0 / kPi;
  return SampleBilinear(views.texture, (lon + 0.5 * views.span_deg) * 10.0, (lat + 45.0) * 10.0, c);
}

RotationViews MakeRotationViews(int num_views,
                                int width_px,
                                int height_px,
                                double hfov_deg,
                                double yaw_step_deg,
                                double pitch_deg,
                                std::uint64_t seed) {
  // Equirectangular texture: 10 px per degree of longitude over the swept range.
  const double span_deg = yaw_step_deg * (num_views - 1) + hfov_deg * 1.6;
  const int tex_w = static_cast<int>(span_deg * 10);
  const int tex_h = static_cast<int>(90 * 10);  // Latitude -45 .. 45 degrees.
  RotationViews out;
  out.texture = MakeTexture(tex_w, tex_h, DeriveSeed(seed, 2));
  out.span_deg = span_deg;
  out.focal_px = 0.5 * width_px / std::tan(0.5 * hfov_deg * kPi / 180.0);
  Eigen::Matrix3d K;
  K << out.focal_px, 0, 0.5 * (width_px - 1), 0, out.focal_px, 0.5 * (height_px - 1), 0, 0, 1;
  const Eigen::Matrix3d K_inv = K.inverse();
  const double yaw0 = -0.5 * yaw_step_deg * (num_views - 1);
  for (int i = 0; i < num_views; ++i) {
    const double yaw = (yaw0 + yaw_step_deg * i) * kPi / 180.0;
    const double pitch = (i % 2 ? pitch_deg : -pitch_deg) * kPi / 180.0;
    // Camera axes: x right, y down, z forward. Yaw about the world y (down) axis.
    const Eigen::Matrix3d R_world_from_camera = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) *
                                                 Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()))
                                                    .toRotationMatrix();
    out.R_camera_from_world.push_back(R_world_from_camera.transpose());
    Image view = Image::Zeros(width_px, height_px, 3, PixelFormat::kUInt8);
    for (int y = 0; y < height_px; ++y) {
      for (int x = 0; x < width_px; ++x) {
        const Eigen::Vector3d d = R_world_from_camera * (K_inv * Eigen::Vector3d(x, y, 1.0));
        for (int c = 0; c < 3; ++c) view.at(x, y, c) = SampleTextureAlongRay(out, d, c);
      }
    }
    out.views.push_back(std::move(view));
  }
  return out;
}

TruthPsnr RotationPanoramaPsnr(const Image& out,
                               const PanoramaMapping& mapping,
                               const std::vector<int>& images,
                               const Eigen::Vector2d& surface_of_pixel0,
                               const RotationViews& truth) {
  const int alpha = out.channels - 1;
  double sum_sq = 0.0;
  TruthPsnr result;
  for (int y = 4; y < out.height_px - 4; y += 2) {
    for (int x = 4; x < out.width_px - 4; x += 2) {
      if (out.at(x, y, alpha) < 1.0f || out.at(x - 4, y, alpha) < 1.0f ||
          out.at(x + 4, y, alpha) < 1.0f || out.at(x, y - 4, alpha) < 1.0f ||
          out.at(x, y + 4, alpha) < 1.0f) {
        continue;
      }
      const Point2 surface = Point2(x, y) + surface_of_pixel0;
      for (std::size_t k = 0; k < images.size(); ++k) {
        const std::optional<Point2> pixel = mapping.SurfaceToImage(static_cast<int>(k), surface);
        const Image& view = truth.views[images[k]];
        if (!pixel || pixel->x() < 2 || pixel->y() < 2 || pixel->x() > view.width_px - 3 ||
            pixel->y() > view.height_px - 3) {
          continue;
        }
        Eigen::Matrix3d K;
        K << truth.focal_px, 0, 0.5 * (view.width_px - 1), 0, truth.focal_px,
            0.5 * (view.height_px - 1), 0, 0, 1;
        const Eigen::Vector3d d =
            truth.R_camera_from_world[images[k]].transpose() * (K.inverse() * pixel->homogeneous());
        for (int c = 0; c < alpha; ++c) {
          const double diff = out.at(x, y, c) - SampleTextureAlongRay(truth, d, c);
          sum_sq += diff * diff;
          ++result.num_samples;
        }
        break;
      }
    }
  }
  result.psnr_db = 10.0 * std::log10(static_cast<double>(result.num_samples) / sum_sq);
  return result;
}

}  // namespace convexstitch::test

namespace convexstitch::test {

double NadirViews::Height(double X, double Y) const {
  // Three smooth hills (products of sines, wavelengths hill_params), each in [0, 1 / 3]:
  // the sum spans [0, 1] at most, scaled to `relief`.
  double h = 0.0;
  for (size_t k = 0; k + 3 < hill_params.size(); k += 4) {
    h +=
        (0.5 / 3.0) * (1.0 + std::sin(2.0 * kPi * X / hill_params[k] + hill_params[k + 2]) *
                                 std::cos(2.0 * kPi * Y / hill_params[k + 1] + hill_params[k + 3]));
  }
  return relief * h;
}

std::optional<Eigen::Vector3d> NadirViews::GroundPoint(int view, const Point2& pixel) const {
  const Eigen::Vector3d ray_camera((pixel.x() - 0.5 * (size.width_px - 1)) / focal_px,
                                   (pixel.y() - 0.5 * (size.height_px - 1)) / focal_px, 1.0);
  const Eigen::Vector3d d = R_camera_from_world[view].transpose() * ray_camera;
  const Eigen::Vector3d& C = centre_world[view];
  if (!(d.z() > 0.0)) return std::nullopt;
  // Fixed point of Z(t) = -Height(X(t), Y(t)): a contraction for mild slopes.
  double height = mean_height;
  Eigen::Vector3d P;
  for (int iteration = 0; iteration < 30; ++iteration) {
    const double t = (-height - C.z()) / d.z();
    P = C + t * d;
    const double next = Height(P.x(), P.y());
    if (std::abs(next - height) < 1e-9) break;
    height = next;
  }
  P.z() = -Height(P.x(), P.y());
  if (!(P.x() >= 0.0 && P.y() >= 0.0 && P.x() <= ground.width_px - 1.0 &&
        P.y() <= ground.height_px - 1.0)) {
    return std::nullopt;
  }
  return P;
}

std::optional<Point2> NadirViews::Project(int view, const Eigen::Vector3d& P) const {
  const Eigen::Vector3d q = R_camera_from_world[view] * (P - centre_world[view]);
  if (!(q.z() > 0.0)) return std::nullopt;
  return Point2(focal_px * q.x() / q.z() + 0.5 * (size.width_px - 1),
                focal_px * q.y() / q.z() + 0.5 * (size.height_px - 1));
}

Eigen::Matrix3d NadirViews::H_plane_from_view(int view) const {
  // x ~ K R (P - C) with P = (X, Y, -mean_height): K R [e1 e2 (-mean_height e3 - C)].
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  K(0, 0) = K(1, 1) = focal_px;
  K(0, 2) = 0.5 * (size.width_px - 1);
  K(1, 2) = 0.5 * (size.height_px - 1);
  Eigen::Matrix3d M;
  M.col(0) = Eigen::Vector3d::UnitX();
  M.col(1) = Eigen::Vector3d::UnitY();
  M.col(2) = Eigen::Vector3d(0.0, 0.0, -mean_height) - centre_world[view];
  Eigen::Matrix3d H = (K * R_camera_from_world[view] * M).inverse();
  return H / H(2, 2);
}

NadirViews MakeNadirViews(int cols,
                          int rows,
                          int width_px,
                          int height_px,
                          double overlap,
                          double relief_fraction,
                          double tilt_deg,
                          double yaw_deg,
                          bool render,
                          std::uint64_t seed) {
  Rng rng(seed);
  NadirViews out;
  out.size = ImageSize{width_px, height_px};
  out.focal_px = 0.9 * width_px;
  out.altitude = out.focal_px;
  out.relief = relief_fraction * out.altitude;
  // Footprint at the mean ground: (altitude - height) / f texels per pixel, about 1.
  const double step_x = width_px * (1.0 - overlap), step_y = height_px * (1.0 - overlap);
  const double margin = 0.35 * width_px;
  const int ground_w = static_cast<int>(2 * margin + width_px + step_x * (cols - 1));
  const int ground_h = static_cast<int>(2 * margin + height_px + step_y * (rows - 1));
  out.ground = MakeTexture(ground_w, ground_h, DeriveSeed(seed, 1));
  for (int k = 0; k < 3; ++k) {  // Wavelengths of 1-3 footprints, random phases.
    out.hill_params.push_back(width_px * rng.Uniform(1.0, 3.0));
    out.hill_params.push_back(width_px * rng.Uniform(1.0, 3.0));
    out.hill_params.push_back(rng.Uniform(0.0, 2.0 * kPi));
    out.hill_params.push_back(rng.Uniform(0.0, 2.0 * kPi));
  }
  // The mean height over the ground texture (a grid average).
  double sum = 0.0;
  int count = 0;
  for (int y = 0; y < ground_h; y += 4) {
    for (int x = 0; x < ground_w; x += 4) {
      sum += out.Height(x, y);
      ++count;
    }
  }
  out.mean_height = sum / count;
  constexpr double kDeg = kPi / 180.0;
  for (int row = 0; row < rows; ++row) {
    for (int col = 0; col < cols; ++col) {
      const double tilt_x = rng.Uniform(-tilt_deg, tilt_deg) * kDeg;
      const double tilt_y = rng.Uniform(-tilt_deg, tilt_deg) * kDeg;
      const double yaw = rng.Uniform(-yaw_deg, yaw_deg) * kDeg;
      const Eigen::Matrix3d R_world_from_camera =
          (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
           Eigen::AngleAxisd(tilt_x, Eigen::Vector3d::UnitX()) *
           Eigen::AngleAxisd(tilt_y, Eigen::Vector3d::UnitY()))
              .matrix();
      out.R_camera_from_world.push_back(R_world_from_camera.transpose());
      out.centre_world.emplace_back(margin + 0.5 * width_px + step_x * col + rng.Uniform(-4, 4),
                                    margin + 0.5 * height_px + step_y * row + rng.Uniform(-4, 4),
                                    -out.altitude);
    }
  }
  if (render) {
    for (int i = 0; i < rows * cols; ++i) {
      Image view = Image::Zeros(width_px, height_px, 3, PixelFormat::kUInt8);
      for (int y = 0; y < height_px; ++y) {
        for (int x = 0; x < width_px; ++x) {
          const std::optional<Eigen::Vector3d> P = out.GroundPoint(i, Point2(x, y));
          if (!P) continue;
          for (int c = 0; c < 3; ++c)
            view.at(x, y, c) = SampleBilinear(out.ground, P->x(), P->y(), c);
        }
      }
      for (float& v : view.pixels) v = std::round(std::clamp(v, 0.0f, 1.0f) * 255.0f) / 255.0f;
      out.views.push_back(std::move(view));
    }
  }
  return out;
}

Eigen::Vector2d PlaneCanvasSize(const std::vector<Eigen::Matrix3d>& H_world_from_image,
                                const std::vector<ImageSize>& sizes,
                                int reference) {
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
  for (size_t i = 0; i < sizes.size(); ++i) {
    const Eigen::Matrix3d H = H_world_from_image[reference].inverse() * H_world_from_image[i];
    const double w = sizes[i].width_px, h = sizes[i].height_px;
    for (int k = 0; k <= 32; ++k) {
      const double t = k / 32.0;
      for (const Point2& x :
           {Point2(t * w, 0), Point2(t * w, h), Point2(0, t * h), Point2(w, t * h)}) {
        const Eigen::Vector2d p = (H * x.homogeneous()).hnormalized();
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
    }
  }
  return hi - lo;
}

}  // namespace convexstitch::test
