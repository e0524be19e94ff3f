#include "features/synthetic_image.h"

#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "convexstitch/core/status.h"

namespace convexstitch::test {
namespace {

// Uniform in [0, 1) from the raw 64-bit output (std::uniform_*_distribution is
// implementation-defined, which would make images differ between standard libraries).
double Uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

cv::Scalar RandomColour(std::mt19937_64& rng) {
  return cv::Scalar(Uniform(rng), Uniform(rng), Uniform(rng));
}

}  // namespace

Image MakeTexturedImage(int width_px, int height_px, std::uint64_t seed, int channels) {
  CONVEXSTITCH_CHECK(channels == 1 || channels == 3, "channels must be 1 or 3");
  std::mt19937_64 rng(seed);
  cv::Mat canvas(height_px, width_px, CV_32FC3);
  const cv::Scalar c0 = RandomColour(rng), c1 = RandomColour(rng);
  for (int y = 0; y < height_px; ++y) {
    for (int x = 0; x < width_px; ++x) {
      const double t =
          0.5 * (static_cast<double>(x) / width_px + static_cast<double>(y) / height_px);
      cv::Vec3f& p = canvas.at<cv::Vec3f>(y, x);
      for (int c = 0; c < 3; ++c)
        p[c] = static_cast<float>(0.3 * ((1 - t) * c0[c] + t * c1[c]) + 0.35);
    }
  }
  const int num_shapes = width_px * height_px / 300;
  for (int i = 0; i < num_shapes; ++i) {
    const cv::Point centre(static_cast<int>(Uniform(rng) * width_px),
                           static_cast<int>(Uniform(rng) * height_px));
    const int size = 2 + static_cast<int>(Uniform(rng) * 14);
    const cv::Scalar colour = RandomColour(rng);
    switch (static_cast<int>(Uniform(rng) * 3)) {
      case 0:
        cv::circle(canvas, centre, size, colour, cv::FILLED, cv::LINE_AA);
        break;
      case 1: {
        const cv::Point corner(centre.x + static_cast<int>((Uniform(rng) - 0.5) * 2 * size),
                               centre.y + static_cast<int>((Uniform(rng) - 0.5) * 2 * size));
        cv::rectangle(canvas, centre, corner, colour, cv::FILLED);
        break;
      }
      default: {
        const cv::Point end(centre.x + static_cast<int>((Uniform(rng) - 0.5) * 4 * size),
                            centre.y + static_cast<int>((Uniform(rng) - 0.5) * 4 * size));
        cv::line(canvas, centre, end, colour, 1 + static_cast<int>(Uniform(rng) * 3), cv::LINE_AA);
      }
    }
  }
  cv::GaussianBlur(canvas, canvas, cv::Size(0, 0), 1.0);
  Image image = Image::Zeros(width_px, height_px, channels, PixelFormat::kUInt8);
  for (int y = 0; y < height_px; ++y) {
    for (int x = 0; x < width_px; ++x) {
      const cv::Vec3f& p = canvas.at<cv::Vec3f>(y, x);
      for (int c = 0; c < channels; ++c) {
        const float v = channels == 1 ? 0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2] : p[c];
        image.at(x, y, c) = std::min(1.0f, std::max(0.0f, v));
      }
    }
  }
  return image;
}

Image WarpImage(const Image& src,
                const Eigen::Matrix3d& H_dst_from_src,
                int width_px,
                int height_px) {
  const cv::Mat src_mat(src.height_px, src.width_px, CV_32FC(src.channels),
                        const_cast<float*>(src.pixels.data()));
  cv::Mat H(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) H.at<double>(r, c) = H_dst_from_src(r, c);
  Image dst = Image::Zeros(width_px, height_px, src.channels, src.source_format);
  cv::Mat dst_mat(height_px, width_px, CV_32FC(src.channels), dst.pixels.data());
  // Without WARP_INVERSE_MAP, OpenCV treats H as the forward map src -> dst.
  cv::warpPerspective(src_mat, dst_mat, H, dst_mat.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                      cv::Scalar::all(0));
  return dst;
}

Eigen::Matrix3d ModerateHomography() {
  const double angle = 8.0 * M_PI / 180.0, scale = 0.9;
  Eigen::Matrix3d similarity;
  similarity << scale * std::cos(angle), -scale * std::sin(angle), 60.0, scale * std::sin(angle),
      scale * std::cos(angle), 10.0, 0.0, 0.0, 1.0;
  Eigen::Matrix3d keystone = Eigen::Matrix3d::Identity();
  keystone(2, 0) = 1.5e-4;
  keystone(2, 1) = -1.0e-4;
  return keystone * similarity;
}

}  // namespace convexstitch::test
