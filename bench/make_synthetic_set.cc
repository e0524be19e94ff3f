// bench_make_synthetic_set: writes a synthetic rotating-camera image set with known geometry
// for the stitching benchmark (docs/benchmarks.md, "Stitching pipeline vs cv::Stitcher").
//
//   bench_make_synthetic_set OUTDIR [--views 7] [--width 2400] [--height 1600] [--hfov 43.6]
//                            [--yaw-step 12] [--pitch 3] [--gain 0.08] [--format jpg|png]
//                            [--quality 95] [--seed 20240611]
//
// The views come from convexstitch::test::MakeRotationViews (tests/support/synthetic_panorama.cc):
// a camera turning in place about the vertical axis in steps of --yaw-step degrees, alternating
// pitch of +-(--pitch) degrees, horizontal field of view --hfov, looking at a procedural
// spherical texture (MakeTexture). No parallax, no lens distortion. Odd views are then multiplied
// by (1 + gain) and even views by (1 - gain) (clamped to [0, 1]) so that exposure compensation
// has something to do.
//
// Writes OUTDIR/view_00.<ext> ... and OUTDIR/truth.json with the ground truth:
//   {"width":..,"height":..,"hfov_deg":..,"focal_px":..,"yaw_step_deg":..,"pitch_deg":..,
//    "views":[{"file":"view_00.jpg","gain":..,"R_camera_from_world":[[..],[..],[..]]},..]}
// with x_view ~ K R_camera_from_world d_world, K = [f 0 (w-1)/2; 0 f (h-1)/2; 0 0 1].
// Never write into the repository; the benchmark script uses a folder under /tmp.
#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "convexstitch/io/image_io.h"
#include "support/synthetic_panorama.h"

namespace {

int Usage(const std::string& why) {
  if (!why.empty()) std::cerr << "bench_make_synthetic_set: " << why << '\n';
  std::cerr << "usage: bench_make_synthetic_set OUTDIR [--views N] [--width W] [--height H]\n"
               "         [--hfov DEG] [--yaw-step DEG] [--pitch DEG] [--gain G]\n"
               "         [--format jpg|png] [--quality Q] [--seed N]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string outdir, format = "jpg";
  int views = 7, width = 2400, height = 1600, quality = 95;
  double hfov = 43.6, yaw_step = 12.0, pitch = 3.0, gain = 0.08;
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
      !(gain >= 0 && gain < 1) || quality < 1 || quality > 100) {
    return Usage("bad value");
  }
  if (format != "jpg" && format != "png") return Usage("--format must be jpg or png");

  std::error_code ec;
  std::filesystem::create_directories(outdir, ec);
  if (ec) {
    std::cerr << "bench_make_synthetic_set: cannot create " << outdir << ": " << ec.message()
              << '\n';
    return 3;
  }

  convexstitch::test::RotationViews set =
      convexstitch::test::MakeRotationViews(views, width, height, hfov, yaw_step, pitch, seed);

  std::ofstream truth(outdir + "/truth.json");
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "{\"width\":%d,\"height\":%d,\"hfov_deg\":%.6f,\"focal_px\":%.6f,"
                "\"yaw_step_deg\":%.6f,\"pitch_deg\":%.6f,\"seed\":%llu,\"views\":[",
                width, height, hfov, set.focal_px, yaw_step, pitch,
                static_cast<unsigned long long>(seed));
  truth << buf;
  convexstitch::SaveImageOptions options;
  options.jpeg_quality = quality;
  for (int i = 0; i < views; ++i) {
    convexstitch::Image& view = set.views[static_cast<size_t>(i)];
    const double g = (i % 2) ? 1.0 + gain : 1.0 - gain;
    for (float& v : view.pixels) v = std::clamp(static_cast<float>(v * g), 0.0f, 1.0f);
    std::snprintf(buf, sizeof buf, "view_%02d.%s", i, format.c_str());
    const std::string name = buf;
    const convexstitch::SaveImageResult saved =
        convexstitch::SaveImage(outdir + "/" + name, view, options);
    if (!saved.ok()) {
      std::cerr << "bench_make_synthetic_set: " << saved.message << '\n';
      return 3;
    }
    const Eigen::Matrix3d& R = set.R_camera_from_world[static_cast<size_t>(i)];
    truth << (i ? "," : "") << "{\"file\":\"" << name << "\",\"gain\":" << g
          << ",\"R_camera_from_world\":[";
    for (int r = 0; r < 3; ++r) {
      std::snprintf(buf, sizeof buf, "%s[%.12f,%.12f,%.12f]", r ? "," : "", R(r, 0), R(r, 1),
                    R(r, 2));
      truth << buf;
    }
    truth << "]}";
    std::cerr << "wrote " << outdir << "/" << name << '\n';
  }
  truth << "]}\n";
  if (!truth.good()) {
    std::cerr << "bench_make_synthetic_set: cannot write " << outdir << "/truth.json\n";
    return 3;
  }
  return 0;
}
