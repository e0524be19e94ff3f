// bench_make_synthetic_set: writes a synthetic image set with known geometry for the stitching
// benchmark (docs/benchmarks.md, "Stitching pipeline vs cv::Stitcher"): a rotating camera
// (--scene rotation, the default) or a planar mosaic (--scene planar).
//
//   bench_make_synthetic_set OUTDIR [--scene rotation|planar] [--views 7] [--width 2400]
//                            [--height 1600] [--hfov 43.6] [--yaw-step 12] [--pitch 3]
//                            [--gain 0.08] [--format jpg|png] [--quality 95] [--seed 20240611]
//                            [--texture equirect|procedural] [--texel-px 2] [--threads 2]
//                            [--overlap 0.3]
//
// --scene planar: the views come from convexstitch::test::MakePlanarViews instead, a camera
// translating over a textured plane (MakeTexture at 1 texel per view pixel) left to right with
// about --overlap fractional overlap, each view with a mild random perspective (up to ~8 %
// corner displacement) and in-plane rotation (up to 4 degrees); gains as below. --hfov,
// --yaw-step, --pitch and --texture do not apply. truth.json then holds
// {"scene":"planar",...,"views":[{"file":..,"gain":..,"H_world_from_view":[[..],[..],[..]]},..]}
// (x_world ~ H x_view, world = the texture's pixel-centre frame).
//
// The views come from convexstitch::test::MakeRotationViews (tests/support/synthetic_panorama.cc):
// a camera turning in place about the vertical axis in steps of --yaw-step degrees, alternating
// pitch of +-(--pitch) degrees, horizontal field of view --hfov, looking at a procedural
// spherical texture (MakeTexture). No parallax, no lens distortion. Odd views are then multiplied
// by (1 + gain) and even views by (1 - gain) (clamped to [0, 1]) so that exposure compensation
// has something to do.
//
// --texture procedural (the large-panorama benchmark, "Large panoramas (issue 5)" in
// docs/benchmarks.md): instead of MakeRotationViews' stored 10 px/degree equirectangular
// texture, every pixel is shaded from an analytic texture on the sphere, evaluated along the
// pixel's ray: three octaves of value noise per channel (lattice cells of 64, 32, 16 texels)
// plus one sharp-edged disc or rectangle (radius 3..28 texels) per 48 x 48-texel cell, edges
// antialiased over one pixel footprint. A texel is --texel-px view pixels at the view centre;
// the texture is periodic in longitude (seamless over 360 degrees) and unbounded in latitude,
// so views of any size and any yaw range are sharp at pixel scale and nothing large is held in
// memory (views are rendered and written one at a time, rows split over --threads; the output
// does not depend on the thread count). All randomness is a SplitMix64 hash of (seed, layer,
// lattice cell): deterministic, no std distributions. Camera rotations are those of
// MakeRotationViews (same yaw0, yaw step, alternating pitch).
//
// Writes OUTDIR/view_00.<ext> ... and OUTDIR/truth.json with the ground truth:
//   {"width":..,"height":..,"hfov_deg":..,"focal_px":..,"yaw_step_deg":..,"pitch_deg":..,
//    "views":[{"file":"view_00.jpg","gain":..,"R_camera_from_world":[[..],[..],[..]]},..]}
// with x_view ~ K R_camera_from_world d_world, K = [f 0 (w-1)/2; 0 f (h-1)/2; 0 0 1].
// Never write into the repository; the benchmark script uses a folder under /tmp.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Geometry>

#include "convexstitch/io/image_io.h"
#include "support/synthetic_panorama.h"

namespace {

constexpr double kPi = 3.14159265358979323846;

// SplitMix64 finalizer: a well-mixed 64-bit hash.
std::uint64_t Mix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::uint64_t CellHash(std::uint64_t seed, int layer, std::int64_t i, std::int64_t j) {
  std::uint64_t h = Mix(seed ^ (static_cast<std::uint64_t>(layer) * 0x632be59bd9b4e019ULL));
  h = Mix(h ^ static_cast<std::uint64_t>(i));
  return Mix(h ^ (static_cast<std::uint64_t>(j) * 0xd1b54a32d192ed03ULL));
}

// Uniform in [0, 1) from the k-th 64-bit draw of a cell.
double Unit(std::uint64_t h, int k) {
  return static_cast<double>(Mix(h + static_cast<std::uint64_t>(k)) >> 11) *
         (1.0 / 9007199254740992.0);
}

// The analytic texture of --texture procedural. Coordinates in texels: u = longitude (periodic
// with period texels_around), v = latitude, both at texels_around / (2 pi) texels per radian.
class ProceduralTexture {
 public:
  ProceduralTexture(std::uint64_t seed, std::int64_t texels_around, double aa_texels)
      : seed_(seed), around_(texels_around), aa_(aa_texels) {}

  std::int64_t texels_around() const { return around_; }

  void Shade(double u, double v, float rgb[3]) const {
    double c[3];
    for (int ch = 0; ch < 3; ++ch) {
      double value = 0.0, amplitude = 0.5;
      for (int octave = 0; octave < 3; ++octave) {
        const int cell = 64 >> octave;
        value += amplitude * Noise(1 + ch * 3 + octave, around_ / cell, u / cell, v / cell);
        amplitude *= 0.5;
      }
      c[ch] = 0.15 + 0.7 * value / 0.875;
    }
    // Shapes: one per kShapeCell^2 cell, centre inside its cell, radius < kShapeCell, so only
    // the 3 x 3 neighbouring cells can cover (u, v). Composited in order of a hashed priority.
    struct Hit {
      double priority, alpha;
      float color[3];
    };
    Hit hits[9];
    int n = 0;
    const std::int64_t period = around_ / kShapeCell;
    const std::int64_t ci = static_cast<std::int64_t>(std::floor(u / kShapeCell));
    const std::int64_t cj = static_cast<std::int64_t>(std::floor(v / kShapeCell));
    for (std::int64_t dj = -1; dj <= 1; ++dj) {
      for (std::int64_t di = -1; di <= 1; ++di) {
        const std::int64_t i = ci + di, j = cj + dj;
        const std::int64_t iw = ((i % period) + period) % period;
        const std::uint64_t h = CellHash(seed_, 100, iw, j);
        const double cx = (static_cast<double>(i) + Unit(h, 0)) * kShapeCell;
        const double cy = (static_cast<double>(j) + Unit(h, 1)) * kShapeCell;
        const double r = 3.0 + 25.0 * Unit(h, 2);
        const bool disc = Unit(h, 3) < 0.5;
        const double dx = u - cx, dy = v - cy;
        const double sd =
            disc ? std::hypot(dx, dy) - r : std::max(std::abs(dx) - r, std::abs(dy) - 0.6 * r);
        const double alpha = std::clamp(0.5 - sd / aa_, 0.0, 1.0);
        if (alpha <= 0.0) continue;
        Hit& hit = hits[n++];
        hit.priority = Unit(h, 4);
        hit.alpha = alpha;
        for (int ch = 0; ch < 3; ++ch) hit.color[ch] = static_cast<float>(Unit(h, 5 + ch));
      }
    }
    // Insertion sort by priority (n <= 9; std::sort trips GCC 12's -Warray-bounds here).
    for (int k = 1; k < n; ++k) {
      for (int m = k; m > 0 && hits[m].priority < hits[m - 1].priority; --m) {
        std::swap(hits[m], hits[m - 1]);
      }
    }
    for (int k = 0; k < n; ++k) {
      for (int ch = 0; ch < 3; ++ch) c[ch] += hits[k].alpha * (hits[k].color[ch] - c[ch]);
    }
    for (int ch = 0; ch < 3; ++ch) rgb[ch] = static_cast<float>(c[ch]);
  }

 private:
  static constexpr int kShapeCell = 48;

  // Value noise in [0, 1] with smoothstep interpolation; lattice periodic in i with `period`.
  double Noise(int layer, std::int64_t period, double x, double y) const {
    const std::int64_t i = static_cast<std::int64_t>(std::floor(x));
    const std::int64_t j = static_cast<std::int64_t>(std::floor(y));
    const double fx = x - static_cast<double>(i), fy = y - static_cast<double>(j);
    const double sx = fx * fx * (3 - 2 * fx), sy = fy * fy * (3 - 2 * fy);
    const auto val = [&](std::int64_t a, std::int64_t b) {
      return Unit(CellHash(seed_, layer, ((a % period) + period) % period, b), 0);
    };
    const double top = val(i, j) * (1 - sx) + val(i + 1, j) * sx;
    const double bottom = val(i, j + 1) * (1 - sx) + val(i + 1, j + 1) * sx;
    return top * (1 - sy) + bottom * sy;
  }

  std::uint64_t seed_;
  std::int64_t around_;
  double aa_;
};

// Renders view i of --texture procedural: K and the rotation as in MakeRotationViews.
convexstitch::Image RenderProceduralView(const ProceduralTexture& texture,
                                         int width,
                                         int height,
                                         double focal,
                                         const Eigen::Matrix3d& R_world_from_camera,
                                         int threads) {
  convexstitch::Image view =
      convexstitch::Image::Zeros(width, height, 3, convexstitch::PixelFormat::kUInt8);
  Eigen::Matrix3d K;
  K << focal, 0, 0.5 * (width - 1), 0, focal, 0.5 * (height - 1), 0, 0, 1;
  const Eigen::Matrix3d M = R_world_from_camera * K.inverse();
  const double texels_per_rad = static_cast<double>(texture.texels_around()) / (2 * kPi);
  const auto rows = [&](int first) {
    for (int y = first; y < height; y += threads) {
      for (int x = 0; x < width; ++x) {
        const Eigen::Vector3d d = M * Eigen::Vector3d(x, y, 1.0);
        const double lon = std::atan2(d.x(), d.z()) + kPi;  // [0, 2 pi]
        const double lat = std::asin(std::clamp(d.y() / d.norm(), -1.0, 1.0));
        float rgb[3];
        texture.Shade(lon * texels_per_rad, lat * texels_per_rad, rgb);
        for (int c = 0; c < 3; ++c) view.at(x, y, c) = rgb[c];
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(rows, t);
  rows(0);
  for (std::thread& t : pool) t.join();
  return view;
}

int Usage(const std::string& why) {
  if (!why.empty()) std::cerr << "bench_make_synthetic_set: " << why << '\n';
  std::cerr << "usage: bench_make_synthetic_set OUTDIR [--views N] [--width W] [--height H]\n"
               "         [--hfov DEG] [--yaw-step DEG] [--pitch DEG] [--gain G]\n"
               "         [--format jpg|png] [--quality Q] [--seed N]\n"
               "         [--texture equirect|procedural] [--texel-px P] [--threads T]\n"
               "         [--scene rotation|planar] [--overlap F]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string outdir, format = "jpg", texture_kind = "equirect", scene = "rotation";
  int views = 7, width = 2400, height = 1600, quality = 95, threads = 2;
  double hfov = 43.6, yaw_step = 12.0, pitch = 3.0, gain = 0.08, texel_px = 2.0, overlap = 0.3;
  std::uint64_t seed = 20240611;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      const auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument("missing value for " + a);
        return argv[++i];
      };
      if (a == "--views")
        views = std::stoi(value());
      else if (a == "--width")
        width = std::stoi(value());
      else if (a == "--height")
        height = std::stoi(value());
      else if (a == "--hfov")
        hfov = std::stod(value());
      else if (a == "--yaw-step")
        yaw_step = std::stod(value());
      else if (a == "--pitch")
        pitch = std::stod(value());
      else if (a == "--gain")
        gain = std::stod(value());
      else if (a == "--format")
        format = value();
      else if (a == "--quality")
        quality = std::stoi(value());
      else if (a == "--seed")
        seed = std::stoull(value());
      else if (a == "--texture")
        texture_kind = value();
      else if (a == "--texel-px")
        texel_px = std::stod(value());
      else if (a == "--threads")
        threads = std::stoi(value());
      else if (a == "--scene")
        scene = value();
      else if (a == "--overlap")
        overlap = std::stod(value());
      else if (a == "-h" || a == "--help")
        return Usage(""), 0;
      else if (!a.empty() && a[0] == '-')
        return Usage("unknown option " + a);
      else if (outdir.empty())
        outdir = a;
      else
        return Usage("more than one OUTDIR");
    }
  } catch (const std::exception& e) {
    return Usage(e.what());
  }
  if (outdir.empty()) return Usage("OUTDIR is required");
  if (views < 2 || width < 16 || height < 16 || !(hfov > 0 && hfov < 170) ||
      !(gain >= 0 && gain < 1) || quality < 1 || quality > 100 || !(texel_px > 0) || threads < 1 ||
      threads > 64) {
    return Usage("bad value");
  }
  if (format != "jpg" && format != "png") return Usage("--format must be jpg or png");
  if (texture_kind != "equirect" && texture_kind != "procedural") {
    return Usage("--texture must be equirect or procedural");
  }
  if (scene != "rotation" && scene != "planar") return Usage("--scene must be rotation or planar");
  if (!(overlap > 0.05 && overlap < 0.95)) return Usage("--overlap must be in (0.05, 0.95)");
  const bool planar = scene == "planar";
  const bool procedural = !planar && texture_kind == "procedural";

  std::error_code ec;
  std::filesystem::create_directories(outdir, ec);
  if (ec) {
    std::cerr << "bench_make_synthetic_set: cannot create " << outdir << ": " << ec.message()
              << '\n';
    return 3;
  }

  convexstitch::test::RotationViews set;
  convexstitch::test::PlanarViews planar_set;
  std::vector<Eigen::Matrix3d> R_world_from_camera;
  std::optional<ProceduralTexture> texture;
  if (planar) {
    planar_set = convexstitch::test::MakePlanarViews(views, width, height, overlap, seed);
    planar_set.world = convexstitch::Image();  // Only the views are written.
  } else if (procedural) {
    set.focal_px = 0.5 * width / std::tan(0.5 * hfov * kPi / 180.0);
    const double yaw0 = -0.5 * yaw_step * (views - 1);
    for (int i = 0; i < views; ++i) {
      const double yaw = (yaw0 + yaw_step * i) * kPi / 180.0;
      const double p = (i % 2 ? pitch : -pitch) * kPi / 180.0;
      const Eigen::Matrix3d R = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(p, Eigen::Vector3d::UnitX()))
                                    .toRotationMatrix();
      R_world_from_camera.push_back(R);
      set.R_camera_from_world.push_back(R.transpose());
    }
    // Texels around the sphere: a multiple of 192 (= lcm of the lattice cells 64, 48) near
    // 2 pi f / texel_px, so every lattice is periodic in longitude.
    const double around = 2 * kPi * set.focal_px / texel_px;
    const std::int64_t texels_around =
        std::max<std::int64_t>(192, std::llround(around / 192.0) * 192);
    // One view pixel at the view centre, in texels.
    const double aa = static_cast<double>(texels_around) / (2 * kPi * set.focal_px);
    texture.emplace(seed, texels_around, aa);
  } else {
    set = convexstitch::test::MakeRotationViews(views, width, height, hfov, yaw_step, pitch, seed);
  }

  std::ofstream truth(outdir + "/truth.json");
  char buf[256];
  if (planar) {
    std::snprintf(buf, sizeof buf,
                  "{\"scene\":\"planar\",\"width\":%d,\"height\":%d,\"overlap\":%.6f,"
                  "\"seed\":%llu,\"views\":[",
                  width, height, overlap, static_cast<unsigned long long>(seed));
  } else {
    std::snprintf(buf, sizeof buf,
                  "{\"width\":%d,\"height\":%d,\"hfov_deg\":%.6f,\"focal_px\":%.6f,"
                  "\"yaw_step_deg\":%.6f,\"pitch_deg\":%.6f,\"seed\":%llu,\"texture\":\"%s\","
                  "\"views\":[",
                  width, height, hfov, set.focal_px, yaw_step, pitch,
                  static_cast<unsigned long long>(seed), texture_kind.c_str());
  }
  truth << buf;
  convexstitch::SaveImageOptions options;
  options.jpeg_quality = quality;
  for (int i = 0; i < views; ++i) {
    convexstitch::Image rendered;
    if (procedural) {
      rendered = RenderProceduralView(*texture, width, height, set.focal_px,
                                      R_world_from_camera[static_cast<size_t>(i)], threads);
    }
    convexstitch::Image& view = procedural ? rendered
                                : planar   ? planar_set.views[static_cast<size_t>(i)]
                                           : set.views[static_cast<size_t>(i)];
    const double g = (i % 2) ? 1.0 + gain : 1.0 - gain;
    for (float& v : view.pixels) v = std::clamp(static_cast<float>(v * g), 0.0f, 1.0f);
    if (procedural) {  // Quantize to 8 bits, as MakeTexture does.
      for (float& v : view.pixels) v = std::round(v * 255.0f) / 255.0f;
    }
    std::snprintf(buf, sizeof buf, "view_%02d.%s", i, format.c_str());
    const std::string name = buf;
    const convexstitch::SaveImageResult saved =
        convexstitch::SaveImage(outdir + "/" + name, view, options);
    if (!saved.ok()) {
      std::cerr << "bench_make_synthetic_set: " << saved.message << '\n';
      return 3;
    }
    const Eigen::Matrix3d& M = planar ? planar_set.H_world_from_view[static_cast<size_t>(i)]
                                      : set.R_camera_from_world[static_cast<size_t>(i)];
    truth << (i ? "," : "") << "{\"file\":\"" << name << "\",\"gain\":" << g << ",\""
          << (planar ? "H_world_from_view" : "R_camera_from_world") << "\":[";
    for (int r = 0; r < 3; ++r) {
      // %g for H: its projective row is ~1e-5.
      std::snprintf(buf, sizeof buf, planar ? "%s[%.17g,%.17g,%.17g]" : "%s[%.12f,%.12f,%.12f]",
                    r ? "," : "", M(r, 0), M(r, 1), M(r, 2));
      truth << buf;
    }
    truth << "]}";
    view = convexstitch::Image();  // Written: free it.
    std::cerr << "wrote " << outdir << "/" << name << '\n';
  }
  truth << "]}\n";
  if (!truth.good()) {
    std::cerr << "bench_make_synthetic_set: cannot write " << outdir << "/truth.json\n";
    return 3;
  }
  return 0;
}
