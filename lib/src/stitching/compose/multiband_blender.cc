// BlendMode::kMultiband: Burt & Adelson Laplacian pyramids of the seam-masked images, split
// between the tiles (the K fine levels, per tile in pass 2) and the canvas (the coarse levels,
// once between the passes from the level-K Gaussians that pass 1 collects).
#include <opencv2/imgproc.hpp>
#include <optional>
#include <utility>

#include "stitching/compose/blender.h"
#include "stitching/compose/layout.h"

namespace convexstitch::internal::compose {
namespace {

// OpenCV's multiband padding: 3 * 2^bands pixels of context around each image.
constexpr int kMultibandGapFactor = 3;

// Per image: the fine-level domain, the ROI grown by the reach of kMaxFineLevels levels and
// aligned to 2^kMaxFineLevels (canvas pixels, inside the padded canvas; empty if the image
// misses the canvas), and Gaussian level `fine` of the gain-corrected warped image (per
// channel) and of its binary seam weight over fine_domain >> fine (filled by pass 1).
struct CoarseImage {
  cv::Rect fine_domain;
  std::vector<cv::Mat> pixels;
  cv::Mat weight;
};

// Pass 1 of multiband for one tile core: level `fine` of one image's Gaussian pyramid (its
// warped pixels over `region`) over the core, into `image`.
void CoarsePixelsOfTile(const cv::Rect& region,
                        const cv::Mat& pixels,
                        const cv::Rect& core,
                        const Layout& layout,
                        int channels,
                        CoarseImage* image) {
  const cv::Rect part = region & core;  // Aligned to 2^fine: both are.
  if (part.empty()) return;
  const cv::Rect src = Shift(part - region.tl(), layout.fine);
  const cv::Rect dst = Shift(part - image->fine_domain.tl(), layout.fine);
  // All channels at once, then split at level `fine` (4^fine times fewer samples): 1.7-2x
  // faster than a pyramid per plane, and equal to it up to float rounding (OpenCV sums the
  // interleaved taps in another order: 1 ulp).
  cv::Mat g = pixels;
  for (int k = 0; k < layout.fine; ++k) cv::pyrDown(g, g);
  const cv::Mat part_g = g(src);
  for (int c = 0; c < channels; ++c) {
    cv::Mat to = image->pixels[static_cast<std::size_t>(c)](dst);
    cv::extractChannel(part_g, to, c);
  }
}

// The same for the binary seam weights of every image of the tile (from its labels).
void CoarseWeightsOfTile(const TileInputs& tile,
                         const cv::Rect& core,
                         const Layout& layout,
                         std::vector<CoarseImage>* images) {
  for (std::size_t e = 0; e < tile.images.size(); ++e) {
    CoarseImage& image = (*images)[static_cast<std::size_t>(tile.images[e])];
    const cv::Rect& region = tile.regions[e];
    const cv::Rect part = region & core;
    if (part.empty()) continue;
    cv::Mat weight = cv::Mat::zeros(region.height, region.width, CV_32F);
    const Label entry = static_cast<Label>(e);
    for (int r = 0; r < region.height; ++r) {
      const Label* l =
          tile.labels.ptr<Label>(region.y - tile.context.y + r) + (region.x - tile.context.x);
      float* w = weight.ptr<float>(r);
      for (int c = 0; c < region.width; ++c) w[c] = l[c] == entry ? 1.0f : 0.0f;
    }
    for (int k = 0; k < layout.fine; ++k) cv::pyrDown(weight, weight);
    const cv::Rect src = Shift(part - region.tl(), layout.fine);
    const cv::Rect dst = Shift(part - image.fine_domain.tl(), layout.fine);
    weight(src).copyTo(image.weight(dst));
  }
}

// The coarse part of the blend, for the whole canvas at level `fine`: Laplacian levels
// fine..bands of every image (from its level-`fine` Gaussian, mirrored beyond its fine domain
// like OpenCV pads each image by 3 * 2^bands px), weighted by the Gaussian pyramid of its seam
// weight, normalized per level and collapsed down to level `fine`. Per channel, CV_32F.
std::vector<cv::Mat> BlendCoarse(const std::vector<CoarseImage>& images,
                                 const Layout& layout,
                                 int channels,
                                 ThreadPool* pool) {
  const int top = layout.bands - layout.fine;  // Levels above `fine`.
  const cv::Rect base = Shift(layout.domain, layout.fine);
  std::vector<std::vector<cv::Mat>> sum(static_cast<std::size_t>(top + 1));
  std::vector<cv::Mat> weight(static_cast<std::size_t>(top + 1));
  for (int j = 0; j <= top; ++j) {
    const cv::Size size(base.width >> j, base.height >> j);
    for (int c = 0; c < channels; ++c) sum[j].push_back(cv::Mat::zeros(size, CV_32F));
    weight[static_cast<std::size_t>(j)] = cv::Mat::zeros(size, CV_32F);
  }
  const int step = 1 << top;
  const int gap = kMultibandGapFactor * step;
  for (const CoarseImage& image : images) {
    if (image.fine_domain.empty()) continue;
    const cv::Rect inner = Shift(image.fine_domain, layout.fine);
    const cv::Rect padded = AlignOut(Grow(inner, gap), step) & base;
    std::vector<cv::Mat> w(static_cast<std::size_t>(top + 1));
    cv::copyMakeBorder(image.weight, w[0], inner.y - padded.y,
                       padded.y + padded.height - inner.y - inner.height, inner.x - padded.x,
                       padded.x + padded.width - inner.x - inner.width, cv::BORDER_CONSTANT,
                       cv::Scalar(0));
    for (int j = 0; j < top; ++j) cv::pyrDown(w[j], w[j + 1]);
    for (int j = 0; j <= top; ++j) weight[j](Shift(padded, j)) += w[j];
    RunParallel(pool, channels, [&](int c) {
      cv::Mat current, next, up;
      cv::copyMakeBorder(image.pixels[static_cast<std::size_t>(c)], current, inner.y - padded.y,
                         padded.y + padded.height - inner.y - inner.height, inner.x - padded.x,
                         padded.x + padded.width - inner.x - inner.width, cv::BORDER_REFLECT);
      for (int j = 0; j <= top; ++j) {
        cv::Mat dst = sum[j][static_cast<std::size_t>(c)](Shift(padded, j));
        if (j < top) {
          cv::pyrDown(current, next);
          cv::pyrUp(next, up, current.size());
          cv::subtract(current, up, up);
          cv::accumulateProduct(up, w[j], dst);
          std::swap(current, next);
        } else {
          cv::accumulateProduct(current, w[j], dst);
        }
      }
    });
  }
  for (cv::Mat& w : weight) cv::max(w, kWeightEps, w);
  std::vector<cv::Mat> result(static_cast<std::size_t>(channels));
  RunParallel(pool, channels, [&](int c) {
    cv::Mat current;
    cv::divide(sum[top][c], weight[top], current);
    cv::Mat up, level;
    for (int j = top - 1; j >= 0; --j) {
      cv::divide(sum[j][c], weight[j], level);
      cv::pyrUp(current, up, level.size());
      current = level + up;
    }
    result[static_cast<std::size_t>(c)] = current;
  });
  return result;
}

// dst += (a - b) * w per channel: a, b, dst CV_32FC(channels) of one size, w CV_32F.
void AccumulateWeightedDifference(
    const cv::Mat& a, const cv::Mat& b, const cv::Mat& w, int channels, cv::Mat& dst) {
  for (int r = 0; r < a.rows; ++r) {
    const float* pa = a.ptr<float>(r);
    const float* pb = b.ptr<float>(r);
    const float* pw = w.ptr<float>(r);
    float* pd = dst.ptr<float>(r);
    if (channels == 3) {
      for (int c = 0; c < a.cols; ++c, pa += 3, pb += 3, pd += 3) {
        const float wc = pw[c];
        pd[0] += (pa[0] - pb[0]) * wc;
        pd[1] += (pa[1] - pb[1]) * wc;
        pd[2] += (pa[2] - pb[2]) * wc;
      }
      continue;
    }
    for (int c = 0; c < a.cols; ++c) {
      const float wc = pw[c];
      for (int k = 0; k < channels; ++k, ++pa, ++pb, ++pd) *pd += (*pa - *pb) * wc;
    }
  }
}

// io += sum / weight per channel: sum, io CV_32FC(channels), weight CV_32F (floored > 0).
void AddNormalized(const cv::Mat& sum, const cv::Mat& weight, int channels, cv::Mat& io) {
  for (int r = 0; r < sum.rows; ++r) {
    const float* ps = sum.ptr<float>(r);
    const float* pw = weight.ptr<float>(r);
    float* pio = io.ptr<float>(r);
    for (int c = 0; c < sum.cols; ++c) {
      const float inv = 1.0f / pw[c];
      for (int k = 0; k < channels; ++k, ++ps, ++pio) *pio += *ps * inv;
    }
  }
}

// Pass 2 of multiband for one tile: the fine Laplacian levels 0 .. fine - 1 of the images that
// own pixels of the context, weighted by the Gaussian pyramids of their seam weights (Burt &
// Adelson), accumulated one image at a time (Add, in entry order), then normalized and
// collapsed onto the coarse blend (Collapse).
class FineBlend {
 public:
  FineBlend(const cv::Rect& context, const Layout& layout, int channels)
      : context_(context), fine_(layout.fine), channels_(channels) {
    for (int k = 0; k < fine_; ++k) {
      const cv::Size size(context.width >> k, context.height >> k);
      sum_.push_back(cv::Mat::zeros(size, CV_32FC(channels)));
      weight_.push_back(cv::Mat::zeros(size, CV_32F));
    }
    w_.resize(static_cast<std::size_t>(fine_));
  }
  // Tile entry `entry`'s warped pixels over its region (labels of `tile` known).
  void Add(const TileInputs& tile, std::size_t entry, const cv::Mat& pixels) {
    const cv::Rect& region = tile.regions[entry];
    w_[0].create(region.height, region.width, CV_32F);
    const Label label = static_cast<Label>(entry);
    for (int r = 0; r < region.height; ++r) {
      const Label* l = tile.labels.ptr<Label>(region.y - context_.y + r) + (region.x - context_.x);
      float* d = w_[0].ptr<float>(r);
      for (int c = 0; c < region.width; ++c) d[c] = l[c] == label ? 1.0f : 0.0f;
    }
    for (int k = 0; k + 1 < fine_; ++k) cv::pyrDown(w_[k], w_[k + 1]);
    const cv::Rect local = region - context_.tl();
    for (int k = 0; k < fine_; ++k) weight_[k](Shift(local, k)) += w_[k];
    // Laplacian level k = G_k - expand(G_k+1), accumulated with weight w_k, all channels at once.
    current_ = pixels;
    for (int k = 0; k < fine_; ++k) {
      cv::pyrDown(current_, next_);
      cv::pyrUp(next_, up_, current_.size());
      cv::Mat dst = sum_[static_cast<std::size_t>(k)](Shift(local, k));
      AccumulateWeightedDifference(current_, up_, w_[static_cast<std::size_t>(k)], channels_, dst);
      std::swap(current_, next_);
    }
    current_.release();
  }
  // The blended colour over the context (CV_32FC(channels)), from the coarse blend `coarse`
  // (per channel, whole canvas at level `fine`).
  cv::Mat Collapse(const std::vector<cv::Mat>& coarse) {
    for (cv::Mat& wk : weight_) cv::max(wk, kWeightEps, wk);
    const cv::Rect coarse_rect = Shift(context_, fine_);
    std::vector<cv::Mat> coarse_planes(static_cast<std::size_t>(channels_));
    for (int c = 0; c < channels_; ++c) {
      coarse_planes[static_cast<std::size_t>(c)] = coarse[static_cast<std::size_t>(c)](coarse_rect);
    }
    cv::Mat current, up;
    cv::merge(coarse_planes, current);
    for (int k = fine_ - 1; k >= 0; --k) {
      cv::pyrUp(current, up, sum_[static_cast<std::size_t>(k)].size());
      AddNormalized(sum_[static_cast<std::size_t>(k)], weight_[static_cast<std::size_t>(k)],
                    channels_, up);
      current = up;
      up = cv::Mat();
    }
    return current;
  }

 private:
  cv::Rect context_;
  int fine_;
  int channels_;
  std::vector<cv::Mat> sum_;     // CV_32FC(channels) per level.
  std::vector<cv::Mat> weight_;  // CV_32F per level.
  std::vector<cv::Mat> w_;       // One image's weight pyramid.
  cv::Mat current_, next_, up_;  // One image's Gaussian / expanded levels.
};

class MultibandTile final : public TileBlender {
 public:
  MultibandTile(const TileRequest& request,
                const Layout& layout,
                int channels,
                bool clamp,
                const std::vector<cv::Mat>& coarse)
      : TileBlender(request),
        channels_(channels),
        clamp_(clamp),
        coarse_(coarse),
        fine_(std::in_place, request.context, layout, channels) {}
  void Add(const TileInputs& tile, std::size_t entry, const cv::Mat& pixels) override {
    fine_->Add(tile, entry, pixels);
  }
  void Finish(const TileInputs& tile, const cv::Rect& core, cv::Mat* out) override {
    const cv::Mat colour = fine_->Collapse(coarse_);
    fine_.reset();
    const cv::Point offset = core.tl() - tile.context.tl();
    RenderCore(tile, core, channels_, clamp_, out, [&](int r, int c, Label, float* px) {
      const float* src =
          colour.ptr<float>(offset.y + r) + static_cast<std::size_t>(offset.x + c) * channels_;
      std::copy(src, src + channels_, px);
    });
  }

 private:
  int channels_;
  bool clamp_;
  const std::vector<cv::Mat>& coarse_;
  std::optional<FineBlend> fine_;
};

class MultibandBlender final : public Blender {
 public:
  explicit MultibandBlender(const BlenderSetup& setup)
      : layout_(setup.layout), channels_(setup.inputs.channels), clamp_(setup.clamp) {
    std::vector<cv::Rect> rois;
    for (const ImagePlan& plan : setup.inputs.plans) rois.push_back(plan.ws.roi);
    fine_domains_ = WarpDomains(rois, layout_);
    images_.resize(rois.size());
    for (std::size_t i = 0; i < rois.size(); ++i) {
      CoarseImage& image = images_[i];
      if (rois[i].empty()) continue;
      image.fine_domain = fine_domains_[i];
      const cv::Rect level = Shift(image.fine_domain, layout_.fine);
      for (int c = 0; c < channels_; ++c) {
        image.pixels.push_back(cv::Mat::zeros(level.size(), CV_32F));
      }
      image.weight = cv::Mat::zeros(level.size(), CV_32F);
    }
  }

  // Every image's level-`fine` Gaussian over its whole fine domain, as soon as it is warped
  // (its pixels dropped then), also where the image itself covers nothing.
  TileRequest Pass1Request(const cv::Rect& core) override {
    TileRequest request;
    request.context = Pass1Context(core, layout_);
    request.domains = &fine_domains_;
    request.images = TileImages::kTouchingDomain;
    request.pixels = TilePixels::kAll;
    request.consume = [this, core](const TileInputs& tile, std::size_t e, const cv::Mat& pixels) {
      CoarsePixelsOfTile(tile.regions[e], pixels, core, layout_, channels_,
                         &images_[static_cast<std::size_t>(tile.images[e])]);
    };
    return request;
  }
  void Pass1Collect(const TileInputs& tile, const cv::Rect& core) override {
    CoarseWeightsOfTile(tile, core, layout_, &images_);
  }
  void BetweenPasses(ThreadPool* pool) override {
    coarse_ = BlendCoarse(images_, layout_, channels_, pool);
    for (CoarseImage& image : images_) {
      image.pixels.clear();
      image.weight.release();
    }
  }
  // The fine levels of the images that own pixels of the context.
  std::unique_ptr<TileBlender> StartTile(const cv::Rect& core) const override {
    TileRequest request;
    request.context = RenderContext(core, layout_);
    request.domains = &fine_domains_;
    request.images = TileImages::kCovering;
    request.pixels = TilePixels::kOwners;
    return std::make_unique<MultibandTile>(request, layout_, channels_, clamp_, coarse_);
  }

 private:
  Layout layout_;
  int channels_;
  bool clamp_;
  std::vector<cv::Rect> fine_domains_;  // Per image.
  std::vector<CoarseImage> images_;     // Per image.
  std::vector<cv::Mat> coarse_;         // Per channel, the canvas at level `fine`.
};

}  // namespace

std::unique_ptr<Blender> MakeMultibandBlender(const BlenderSetup& setup) {
  return std::make_unique<MultibandBlender>(setup);
}

}  // namespace convexstitch::internal::compose
