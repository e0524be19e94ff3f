// Graph-cut seams on synthetic seam grids: images cut from one procedural "world" in canvas cell
// coordinates, so that their content agrees wherever they overlap except where a test plants an
// object in one image only (a moving object that would leave a ghost).
#include "stitching/seam_graphcut.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "convexstitch/core/status.h"

namespace convexstitch::internal {
namespace {

// The seam may clip the outermost ring of the object's cells (the cut runs between cells, and
// Sobel smears the object's edge by a cell): the object is checked one cell inside its radius.
constexpr double kObjectBorderToleranceCells = 1.0;

using Colour = cv::Vec3f;
using ColourFn = std::function<Colour(int x, int y)>;  // Canvas cell coordinates.
using CoverFn = std::function<bool(int x, int y)>;     // Canvas cell coordinates.

// Mildly textured background, identical in every image.
Colour World(int x, int y) {
  const float t = 0.1f * static_cast<float>(std::sin(0.35 * x) * std::cos(0.27 * y));
  return {0.30f + t, 0.35f - t, 0.25f + 0.5f * t};
}

struct Disc {
  double cx, cy, radius;
  bool Contains(int x, int y, double margin = 0.0) const {
    const double dx = x - cx, dy = y - cy;
    return dx * dx + dy * dy <= (radius - margin) * (radius - margin);
  }
};

// A bright, textured object (a checkerboard of two bright colours).
Colour DiscColour(int x, int y) {
  return ((x / 2 + y / 2) % 2 == 0) ? Colour(0.95f, 0.9f, 0.6f) : Colour(0.7f, 0.95f, 0.85f);
}

SeamCellImage MakeImage(
    const cv::Rect& cells,
    const ColourFn& colour,
    int channels = 3,
    const CoverFn& covers = [](int, int) { return true; }) {
  SeamCellImage image;
  image.cells = cells;
  image.colour = cv::Mat(cells.size(), CV_32FC(channels), cv::Scalar::all(0));
  image.mask = cv::Mat(cells.size(), CV_8U, cv::Scalar(0));
  for (int y = 0; y < cells.height; ++y) {
    float* px = image.colour.ptr<float>(y);
    for (int x = 0; x < cells.width; ++x) {
      const int u = cells.x + x, v = cells.y + y;
      const Colour c = colour(u, v);
      for (int k = 0; k < channels; ++k) {
        // Grey for one channel; extra channels beyond three carry noise that must be ignored.
        const float value = channels == 1 ? (c[0] + c[1] + c[2]) / 3.0f
                            : k < 3       ? c[k]
                                          : static_cast<float>((u * 7 + v * 13) % 5);
        px[static_cast<std::size_t>(x) * channels + k] = value;
      }
      if (covers(u, v)) image.mask.at<std::uint8_t>(y, x) = 255;
    }
  }
  return image;
}

bool Covers(const SeamCellImage& image, int u, int v) {
  return image.cells.contains(cv::Point(u, v)) &&
         image.mask.at<std::uint8_t>(v - image.cells.y, u - image.cells.x) != 0;
}
bool Assigned(const SeamCellImage& image, const cv::Mat& seam, int u, int v) {
  return image.cells.contains(cv::Point(u, v)) &&
         seam.at<std::uint8_t>(v - image.cells.y, u - image.cells.x) == 255;
}

cv::Rect UnionOf(const std::vector<SeamCellImage>& images) {
  cv::Rect all;
  for (const SeamCellImage& image : images) {
    if (image.cells.empty()) continue;
    all = all.empty() ? image.cells : (all | image.cells);
  }
  return all;
}

// The contract: binary masks of cells.size(), every covered cell assigned to exactly one image
// that covers it, no uncovered cell assigned.
void ExpectPartition(const std::vector<SeamCellImage>& images, const std::vector<cv::Mat>& seams) {
  ASSERT_EQ(seams.size(), images.size());
  for (std::size_t i = 0; i < images.size(); ++i) {
    ASSERT_EQ(seams[i].type(), CV_8UC1) << "image " << i;
    ASSERT_EQ(seams[i].size(), images[i].cells.size()) << "image " << i;
    for (int y = 0; y < seams[i].rows; ++y) {
      for (int x = 0; x < seams[i].cols; ++x) {
        const std::uint8_t value = seams[i].at<std::uint8_t>(y, x);
        ASSERT_TRUE(value == 0 || value == 255) << "image " << i << " cell " << x << "," << y;
      }
    }
  }
  const cv::Rect all = UnionOf(images);
  int bad = 0;
  for (int v = all.y; v < all.y + all.height; ++v) {
    for (int u = all.x; u < all.x + all.width; ++u) {
      int covering = 0, assigned = 0;
      for (std::size_t i = 0; i < images.size(); ++i) {
        const bool covers = Covers(images[i], u, v);
        const bool owns = Assigned(images[i], seams[i], u, v);
        covering += covers;
        assigned += owns;
        if (owns && !covers) ++bad;
      }
      if (assigned != (covering > 0 ? 1 : 0)) ++bad;
    }
  }
  EXPECT_EQ(bad, 0) << "cells violating the partition contract";
}

// Each image keeps every cell no other image covers.
void ExpectExclusiveCellsKept(const std::vector<SeamCellImage>& images,
                              const std::vector<cv::Mat>& seams) {
  for (std::size_t i = 0; i < images.size(); ++i) {
    int lost = 0;
    const cv::Rect& r = images[i].cells;
    for (int v = r.y; v < r.y + r.height; ++v) {
      for (int u = r.x; u < r.x + r.width; ++u) {
        if (!Covers(images[i], u, v)) continue;
        bool shared = false;
        for (std::size_t j = 0; j < images.size(); ++j) shared |= j != i && Covers(images[j], u, v);
        if (!shared && !Assigned(images[i], seams[i], u, v)) ++lost;
      }
    }
    EXPECT_EQ(lost, 0) << "exclusive cells lost by image " << i;
  }
}

// Indices of the images owning the cells of `disc` (one cell inside its border).
std::vector<int> DiscOwners(const std::vector<SeamCellImage>& images,
                            const std::vector<cv::Mat>& seams,
                            const Disc& disc) {
  std::vector<int> owners;
  const int x0 = static_cast<int>(std::floor(disc.cx - disc.radius));
  const int x1 = static_cast<int>(std::ceil(disc.cx + disc.radius));
  const int y0 = static_cast<int>(std::floor(disc.cy - disc.radius));
  const int y1 = static_cast<int>(std::ceil(disc.cy + disc.radius));
  for (int v = y0; v <= y1; ++v) {
    for (int u = x0; u <= x1; ++u) {
      if (!disc.Contains(u, v, kObjectBorderToleranceCells)) continue;
      for (std::size_t i = 0; i < images.size(); ++i) {
        if (Assigned(images[i], seams[i], u, v)) owners.push_back(static_cast<int>(i));
      }
    }
  }
  std::sort(owners.begin(), owners.end());
  owners.erase(std::unique(owners.begin(), owners.end()), owners.end());
  return owners;
}

// Exact Euclidean distance from the centre of cell (u, v) to the border of rectangle r (in
// cells, pixel-centre convention): the distance (Voronoi) seam's criterion.
double DistanceToBorder(const cv::Rect& r, int u, int v) {
  return std::min(
      {u - r.x + 0.5, r.x + r.width - u - 0.5, v - r.y + 0.5, r.y + r.height - v - 0.5});
}

// The images the distance (Voronoi) seam would give the cells of `disc` to: each cell to the
// covering image whose border is farthest.
std::vector<int> DistanceSeamOwners(const std::vector<SeamCellImage>& images, const Disc& disc) {
  std::vector<int> owners;
  for (int v = static_cast<int>(disc.cy - disc.radius); v <= disc.cy + disc.radius; ++v) {
    for (int u = static_cast<int>(disc.cx - disc.radius); u <= disc.cx + disc.radius; ++u) {
      if (!disc.Contains(u, v, kObjectBorderToleranceCells)) continue;
      int best = -1;
      double best_distance = -1.0;
      for (std::size_t i = 0; i < images.size(); ++i) {
        if (!Covers(images[i], u, v)) continue;
        const double d = DistanceToBorder(images[i].cells, u, v);
        if (d > best_distance) {
          best_distance = d;
          best = static_cast<int>(i);
        }
      }
      owners.push_back(best);
    }
  }
  std::sort(owners.begin(), owners.end());
  owners.erase(std::unique(owners.begin(), owners.end()), owners.end());
  return owners;
}

// Two images overlapping in a 60-cell band; image A shows an object in the middle of the band
// that image B lacks.
struct GhostScene {
  Disc disc{70.0, 40.0, 10.0};
  std::vector<SeamCellImage> images;
  explicit GhostScene(int channels) {
    const Disc object = disc;
    images.push_back(MakeImage(
        cv::Rect(0, 0, 100, 80),
        [object](int u, int v) { return object.Contains(u, v) ? DiscColour(u, v) : World(u, v); },
        channels));
    images.push_back(MakeImage(cv::Rect(40, 0, 100, 80), World, channels));
  }
};

class SeamGraphCutGhostTest : public ::testing::TestWithParam<int> {};

TEST_P(SeamGraphCutGhostTest, KeepsTheMovingObjectWhole) {
  const GhostScene scene(GetParam());
  const std::vector<SeamCellImage>& images = scene.images;

  // The scene does what it claims: the distance seam splits the object between the images.
  ASSERT_EQ(DistanceSeamOwners(images, scene.disc).size(), 2u);

  const std::vector<cv::Mat> seams = FindGraphCutSeams(images);
  ExpectPartition(images, seams);
  ExpectExclusiveCellsKept(images, seams);
  EXPECT_EQ(DiscOwners(images, seams, scene.disc).size(), 1u);
}

INSTANTIATE_TEST_SUITE_P(Channels,
                         SeamGraphCutGhostTest,
                         ::testing::Values(1, 3, 4),
                         [](const ::testing::TestParamInfo<int>& param_info) {
                           return "C" + std::to_string(param_info.param);
                         });

TEST(SeamGraphCutTest, IdenticalContentPartitionsTheOverlap) {
  // B's mask is a trapezoid (as a warped image's would be), so the overlap is not a rectangle.
  const cv::Rect b_cells(30, 5, 60, 50);
  const std::vector<SeamCellImage> images = {
      MakeImage(cv::Rect(0, 0, 60, 50), World), MakeImage(b_cells, World, 3, [&](int u, int v) {
        return (u - b_cells.x) >= (v - b_cells.y) / 3 && (u - b_cells.x) < 60 - (v - b_cells.y) / 4;
      })};
  const std::vector<cv::Mat> seams = FindGraphCutSeams(images);
  ExpectPartition(images, seams);
  ExpectExclusiveCellsKept(images, seams);
}

// Three images: A and B side by side, C below both, overlapping them in a 20-cell band, with a
// region all three cover. C shows an object that B lacks in the band B and C share (and A
// does not cover), where the distance seam between B and C runs.
//
// An object inside the triple overlap is not guaranteed to stay whole: OpenCV cuts the pairs
// one after the other, and the (A, B) cut, which cannot see C, may already split the object's
// cells between A and B.
struct ThreeImageScene {
  Disc disc{80.0, 60.0, 6.0};
  std::vector<SeamCellImage> images;
  ThreeImageScene() {
    const Disc object = disc;
    images.push_back(MakeImage(cv::Rect(0, 0, 60, 70), World));
    images.push_back(MakeImage(cv::Rect(40, 0, 60, 70), World));
    images.push_back(MakeImage(cv::Rect(20, 50, 100, 30), [object](int u, int v) {
      return object.Contains(u, v) ? DiscColour(u, v) : World(u, v);
    }));
  }
};

TEST(SeamGraphCutTest, ThreeImagesPartitionTheirUnion) {
  const ThreeImageScene scene;
  ASSERT_EQ(DistanceSeamOwners(scene.images, scene.disc), (std::vector<int>{1, 2}));
  const std::vector<cv::Mat> seams = FindGraphCutSeams(scene.images);
  ExpectPartition(scene.images, seams);
  ExpectExclusiveCellsKept(scene.images, seams);
  for (std::size_t i = 0; i < seams.size(); ++i) {
    EXPECT_GT(cv::countNonZero(seams[i]), 0) << "image " << i;
  }
  EXPECT_EQ(DiscOwners(scene.images, seams, scene.disc).size(), 1u);
}

void ExpectIdentical(const std::vector<cv::Mat>& a, const std::vector<cv::Mat>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].size(), b[i].size());
    EXPECT_EQ(cv::countNonZero(a[i] != b[i]), 0) << "image " << i;
  }
}

TEST(SeamGraphCutTest, DeterministicAcrossCallsAndThreadCounts) {
  const GhostScene ghost(3);
  const ThreeImageScene three;
  const std::vector<cv::Mat> ghost_first = FindGraphCutSeams(ghost.images);
  const std::vector<cv::Mat> three_first = FindGraphCutSeams(three.images);
  ExpectIdentical(ghost_first, FindGraphCutSeams(ghost.images));
  ExpectIdentical(three_first, FindGraphCutSeams(three.images));

  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const std::vector<cv::Mat> ghost_single = FindGraphCutSeams(ghost.images);
  const std::vector<cv::Mat> three_single = FindGraphCutSeams(three.images);
  cv::setNumThreads(threads);
  ExpectIdentical(ghost_first, ghost_single);
  ExpectIdentical(three_first, three_single);
}

TEST(SeamGraphCutTest, NoImages) { EXPECT_TRUE(FindGraphCutSeams({}).empty()); }

TEST(SeamGraphCutTest, OneImageKeepsItsMask) {
  SeamCellImage image =
      MakeImage(cv::Rect(-5, 3, 20, 10), World, 3, [](int u, int v) { return (u + v) % 7 != 0; });
  image.mask.setTo(1, image.mask);  // Any non-zero value counts as covered.
  const std::vector<cv::Mat> seams = FindGraphCutSeams({image});
  ASSERT_EQ(seams.size(), 1u);
  EXPECT_EQ(cv::countNonZero(seams[0] != (image.mask != 0)), 0);
}

TEST(SeamGraphCutTest, ImagesWithoutOverlapKeepTheirMasks) {
  // Adjacent rectangles, and two overlapping rectangles whose masks (triangles) do not overlap.
  const std::vector<SeamCellImage> images = {
      MakeImage(cv::Rect(0, 0, 10, 10), World), MakeImage(cv::Rect(10, 0, 10, 10), World),
      MakeImage(cv::Rect(0, 20, 10, 10), World, 3, [](int u, int v) { return u < v - 20; }),
      MakeImage(cv::Rect(0, 20, 10, 10), World, 3, [](int u, int v) { return u >= v - 20; })};
  const std::vector<cv::Mat> seams = FindGraphCutSeams(images);
  ExpectPartition(images, seams);
  for (std::size_t i = 0; i < images.size(); ++i) {
    EXPECT_EQ(cv::countNonZero(seams[i] != images[i].mask), 0) << "image " << i;
  }
}

TEST(SeamGraphCutTest, EmptyImagesAreIgnored) {
  SeamCellImage empty;  // No cells, no colour, no mask.
  empty.cells = cv::Rect(50, 50, 0, 7);
  SeamCellImage uncovered =
      MakeImage(cv::Rect(5, 5, 10, 10), World, 3, [](int, int) { return false; });
  const std::vector<SeamCellImage> images = {empty, MakeImage(cv::Rect(0, 0, 20, 20), World),
                                             uncovered, MakeImage(cv::Rect(10, 10, 20, 20), World)};
  const std::vector<cv::Mat> seams = FindGraphCutSeams(images);
  ExpectPartition(images, seams);
  ExpectExclusiveCellsKept(images, seams);
  EXPECT_TRUE(seams[0].empty());
  EXPECT_EQ(cv::countNonZero(seams[2]), 0);
}

TEST(SeamGraphCutTest, SliversOneCellWide) {
  // A column and a row inside a large image, a column crossing the row, a single cell shared
  // by two 1x1 images, and a column only partly inside the large image.
  const std::vector<SeamCellImage> images = {
      MakeImage(cv::Rect(0, 0, 30, 30), World),    MakeImage(cv::Rect(5, 0, 1, 30), World),
      MakeImage(cv::Rect(0, 12, 30, 1), World),    MakeImage(cv::Rect(12, 2, 1, 20), World),
      MakeImage(cv::Rect(40, 40, 1, 1), World),    MakeImage(cv::Rect(40, 40, 1, 1), World),
      MakeImage(cv::Rect(29, 20, 1, 20), World, 1)};
  const std::vector<cv::Mat> seams = FindGraphCutSeams(images);
  ExpectPartition(images, seams);
  ExpectExclusiveCellsKept(images, seams);
  // The shared single cell goes to the lower index.
  EXPECT_EQ(seams[4].at<std::uint8_t>(0, 0), 255);
  EXPECT_EQ(seams[5].at<std::uint8_t>(0, 0), 0);
  // The large image, deep inside, wins the cells the slivers share with it.
  EXPECT_EQ(cv::countNonZero(seams[0]), 30 * 30);
}

TEST(SeamGraphCutTest, NonFiniteColoursDoNotBreakTheCut) {
  std::vector<SeamCellImage> images = {MakeImage(cv::Rect(0, 0, 30, 20), World),
                                       MakeImage(cv::Rect(15, 0, 30, 20), World)};
  images[0].colour.at<cv::Vec3f>(10, 20) =
      cv::Vec3f(std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                -std::numeric_limits<float>::infinity());
  const std::vector<cv::Mat> seams = FindGraphCutSeams(images);
  ExpectPartition(images, seams);
  ExpectExclusiveCellsKept(images, seams);
}

TEST(SeamGraphCutTest, RejectsMalformedInput) {
  const SeamCellImage good = MakeImage(cv::Rect(0, 0, 10, 10), World);
  SeamCellImage bad_mask_size = good;
  bad_mask_size.mask = cv::Mat(9, 10, CV_8U, cv::Scalar(255));
  SeamCellImage bad_mask_type = good;
  bad_mask_type.mask = cv::Mat(10, 10, CV_32F, cv::Scalar(1));
  SeamCellImage bad_colour = good;
  bad_colour.colour = cv::Mat(10, 10, CV_8UC3, cv::Scalar::all(0));
  SeamCellImage negative = good;
  negative.cells.width = -1;
  for (const SeamCellImage& bad : {bad_mask_size, bad_mask_type, bad_colour, negative}) {
    EXPECT_THROW(FindGraphCutSeams({good, bad}), PreconditionError);
  }
}

}  // namespace
}  // namespace convexstitch::internal
