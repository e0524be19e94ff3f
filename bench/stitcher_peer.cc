// bench_cv_stitcher: the peer of `convexstitch stitch` in the stitching benchmark
// (docs/benchmarks.md, "Stitching pipeline vs cv::Stitcher"; driven by scripts/bench_stitch.sh).
//
//   bench_cv_stitcher --mode panorama|scans -o OUT [--cameras FILE] IMAGES...
//
// Runs OpenCV's cv::Stitcher through its C++ API with the preset of the mode and every other
// setting at its default (registration 0.6 MP, seams 0.1 MP, compositing ORIG_RESOL = full
// resolution, ORB, graph-cut seams, multiband blending; PANORAMA: homography estimator, ray
// bundle adjustment, horizontal wave correction, spherical warper, block gain compensation;
// SCANS: affine model, no exposure compensation). OpenCV picks its own thread count (all cores).
//
// Images are loaded with cv::imread and the result written with cv::imwrite. That is fine for a
// peer harness: it is what a cv::Stitcher user would do, and it keeps convexstitch's own I/O
// out of the peer's numbers. (The library itself loads images through convexstitch::io.)
//
// Prints one line per stage and a final JSON line on stdout:
//   {"status":"ok","status_code":0,"width":W,"height":H,"load_s":..,"estimate_s":..,
//    "compose_s":..,"write_s":..,"total_s":..,"images_used":[..]}
// With --cameras FILE it also writes the estimated cameras as JSON: per used image the focal
// length and principal point rescaled to full input resolution (divided by workScale()) and R.
//
// Exit codes: 0 ok, 1 cv::Stitcher failed, 2 usage, 3 I/O.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/stitching.hpp>

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

const char* StatusName(cv::Stitcher::Status s) {
  switch (s) {
    case cv::Stitcher::OK:
      return "ok";
    case cv::Stitcher::ERR_NEED_MORE_IMGS:
      return "err_need_more_imgs";
    case cv::Stitcher::ERR_HOMOGRAPHY_EST_FAIL:
      return "err_homography_est_fail";
    case cv::Stitcher::ERR_CAMERA_PARAMS_ADJUST_FAIL:
      return "err_camera_params_adjust_fail";
  }
  return "unknown";
}

int Usage(const char* why) {
  if (why != nullptr) std::cerr << "bench_cv_stitcher: " << why << '\n';
  std::cerr << "usage: bench_cv_stitcher --mode panorama|scans -o OUT [--cameras FILE] IMAGES...\n";
  return 2;
}

void PrintResult(const char* status,
                 int code,
                 int w,
                 int h,
                 double load_s,
                 double estimate_s,
                 double compose_s,
                 double write_s,
                 double total_s,
                 const std::vector<int>& used) {
  std::printf(
      "{\"status\":\"%s\",\"status_code\":%d,\"width\":%d,\"height\":%d,\"load_s\":%.3f,"
      "\"estimate_s\":%.3f,\"compose_s\":%.3f,\"write_s\":%.3f,\"total_s\":%.3f,"
      "\"threads\":%d,\"images_used\":[",
      status, code, w, h, load_s, estimate_s, compose_s, write_s, total_s, cv::getNumThreads());
  for (size_t i = 0; i < used.size(); ++i) std::printf("%s%d", i ? "," : "", used[i]);
  std::printf("]}\n");
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  std::string mode_name, output, cameras_path;
  std::vector<std::string> inputs;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if ((a == "--mode" || a == "-o" || a == "--output" || a == "--cameras") && i + 1 >= argc) {
      return Usage("missing value");
    }
    if (a == "--mode") {
      mode_name = argv[++i];
    } else if (a == "-o" || a == "--output") {
      output = argv[++i];
    } else if (a == "--cameras") {
      cameras_path = argv[++i];
    } else if (a == "-h" || a == "--help") {
      Usage(nullptr);
      return 0;
    } else if (!a.empty() && a[0] == '-') {
      return Usage(("unknown option " + a).c_str());
    } else {
      inputs.push_back(a);
    }
  }
  cv::Stitcher::Mode mode;
  if (mode_name == "panorama") {
    mode = cv::Stitcher::PANORAMA;
  } else if (mode_name == "scans") {
    mode = cv::Stitcher::SCANS;
  } else {
    return Usage("--mode must be panorama or scans");
  }
  if (output.empty()) return Usage("-o OUT is required");
  if (inputs.size() < 2) return Usage("need at least two images");

  const Clock::time_point t0 = Clock::now();
  std::vector<cv::Mat> images;
  for (const std::string& path : inputs) {
    cv::Mat m = cv::imread(path, cv::IMREAD_COLOR);
    if (m.empty()) {
      std::cerr << "bench_cv_stitcher: cannot read " << path << '\n';
      return 3;
    }
    images.push_back(std::move(m));
  }
  const Clock::time_point t1 = Clock::now();
  std::cerr << "load: " << Seconds(t0, t1) << " s (" << images.size() << " images)\n";

  cv::Ptr<cv::Stitcher> stitcher = cv::Stitcher::create(mode);
  // Defaults kept as they are; stated here so that the log shows what ran.
  std::cerr << "mode " << mode_name << ", registration " << stitcher->registrationResol()
            << " MP, seam " << stitcher->seamEstimationResol() << " MP, compositing "
            << stitcher->compositingResol() << " (ORIG_RESOL = -1), threads " << cv::getNumThreads()
            << '\n';

  cv::Stitcher::Status status = stitcher->estimateTransform(images);
  const Clock::time_point t2 = Clock::now();
  std::cerr << "estimateTransform: " << Seconds(t1, t2) << " s, " << StatusName(status) << '\n';
  if (status != cv::Stitcher::OK) {
    PrintResult(StatusName(status), static_cast<int>(status), 0, 0, Seconds(t0, t1),
                Seconds(t1, t2), 0.0, 0.0, Seconds(t0, Clock::now()), {});
    return 1;
  }
  cv::Mat pano;
  status = stitcher->composePanorama(pano);
  const Clock::time_point t3 = Clock::now();
  std::cerr << "composePanorama: " << Seconds(t2, t3) << " s, " << StatusName(status) << '\n';
  if (status != cv::Stitcher::OK) {
    PrintResult(StatusName(status), static_cast<int>(status), 0, 0, Seconds(t0, t1),
                Seconds(t1, t2), Seconds(t2, t3), 0.0, Seconds(t0, Clock::now()), {});
    return 1;
  }
  // Release the inputs before writing, as a caller done with them would.
  images.clear();
  bool written = false;
  try {
    written = cv::imwrite(output, pano);
  } catch (const cv::Exception& e) {
    std::cerr << "bench_cv_stitcher: " << e.what() << '\n';
  }
  const Clock::time_point t4 = Clock::now();
  std::cerr << "write: " << Seconds(t3, t4) << " s\n";
  const std::vector<int> used = stitcher->component();

  if (!cameras_path.empty()) {
    std::ofstream out(cameras_path);
    out.precision(17);
    const double s = stitcher->workScale();
    const std::vector<cv::detail::CameraParams> cams = stitcher->cameras();
    out << "{\"work_scale\":" << s << ",\"cameras\":[";
    for (size_t i = 0; i < cams.size(); ++i) {
      cv::Mat R;
      cams[i].R.convertTo(R, CV_64F);
      out << (i ? "," : "") << "{\"image\":" << (i < used.size() ? used[i] : -1)
          << ",\"focal_px\":" << cams[i].focal / s << ",\"aspect\":" << cams[i].aspect
          << ",\"ppx\":" << cams[i].ppx / s << ",\"ppy\":" << cams[i].ppy / s << ",\"R\":[";
      for (int r = 0; r < 3; ++r) {
        out << (r ? "," : "") << '[' << R.at<double>(r, 0) << ',' << R.at<double>(r, 1) << ','
            << R.at<double>(r, 2) << ']';
      }
      out << "]}";
    }
    out << "]}\n";
  }
  if (!written) {
    std::cerr << "bench_cv_stitcher: cannot write " << output << '\n';
    PrintResult("io_error", -1, pano.cols, pano.rows, Seconds(t0, t1), Seconds(t1, t2),
                Seconds(t2, t3), Seconds(t3, t4), Seconds(t0, t4), used);
    return 3;
  }
  PrintResult("ok", 0, pano.cols, pano.rows, Seconds(t0, t1), Seconds(t1, t2), Seconds(t2, t3),
              Seconds(t3, t4), Seconds(t0, t4), used);
  return 0;
}
