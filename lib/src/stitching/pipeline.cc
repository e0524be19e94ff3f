#include "convexstitch/stitching/pipeline.h"

#include <Eigen/Dense>
#include <algorithm>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <memory>
#include <numeric>

#include "convexstitch/core/rng.h"
#include "convexstitch/core/thread_pool.h"
#include "convexstitch/geometry/checks.h"
#include "convexstitch/io/image_io.h"
#include "convexstitch/io/image_stream.h"
#include "internal/enum_names.h"
#include "internal/parallel.h"

namespace convexstitch {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Registration-resolution pixel -> full-resolution pixel, for the pixel-centre convention of
// io/image.h: x_full + 0.5 = (x_reg + 0.5) * full / reg.
Point2 ToFullResolution(const Point2& p, double sx, double sy) {
  return Point2((p.x() + 0.5) * sx - 0.5, (p.y() + 0.5) * sy - 0.5);
}

// Full-resolution pixels are kept as file codes only when all inputs' codes fit their share of
// the budget (kKeepCodesBudgetFraction); otherwise compositing reads them again through the
// bounded cache.
struct LoadedImage {
  ImageSize size;                                   // Full resolution, upright.
  ImageFeatures features;                           // Keypoints already in full-resolution pixels.
  std::shared_ptr<const CodedImageSource> codes;    // Or null: read through the cache.
  std::shared_ptr<const CodedImageSource> preview;  // For the seam stage (MakePreview).
};

// The seam stage's preview of an input (Compose's `previews`): its registration image averaged
// over 2 x 2 blocks, in the file's sample type. For an 8-bit RGB input at the default 0.6 MP
// registration size that is 0.45 MB; without it the seam stage would decode every input file
// once more (20 MP benchmark set: ~0.3 s of 0.6 s). Null when the image is too small to halve.
std::shared_ptr<const CodedImageSource> MakePreview(const Image& work) {
  const int w = work.width_px / 2, h = work.height_px / 2, c = work.channels;
  if (w < 1 || h < 1) return nullptr;
  const PixelFormat format = work.source_format;
  const std::size_t count = static_cast<std::size_t>(w) * h * c;
  std::vector<unsigned char> codes(count * BytesPerSample(format));
  const float code_max = format == PixelFormat::kUInt8 ? 255.0f : 65535.0f;
  std::size_t k = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int ch = 0; ch < c; ++ch, ++k) {
        const float mean =
            0.25f * (work.at(2 * x, 2 * y, ch) + work.at(2 * x + 1, 2 * y, ch) +
                     work.at(2 * x, 2 * y + 1, ch) + work.at(2 * x + 1, 2 * y + 1, ch));
        if (format == PixelFormat::kFloat32) {
          std::memcpy(codes.data() + k * sizeof(float), &mean, sizeof(float));
          continue;
        }
        const float code = std::nearbyint(std::clamp(mean, 0.0f, 1.0f) * code_max);
        if (format == PixelFormat::kUInt8) {
          codes[k] = static_cast<std::uint8_t>(code);
        } else {
          const auto code16 = static_cast<std::uint16_t>(code);
          std::memcpy(codes.data() + k * sizeof(std::uint16_t), &code16, sizeof(code16));
        }
      }
    }
  }
  return std::make_shared<const CodedImageSource>(w, h, c, format, std::move(codes));
}

// Returns the heap memory freed by a stage (decoded images, SIFT pyramids) to the system: the
// worker threads' malloc arenas keep it otherwise, and the next stage's peak adds to it.
void ReleaseFreedMemory() {
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
}

// Separates the matcher's per-pair seeds from the estimator's (both derive from options.seed).
constexpr std::uint64_t kMatcherSeedSalt = 0x6B64666F72657374ULL;  // "kdforest"
// Derives the candidate selection's kd-forest seed from options.seed.
constexpr std::uint64_t kCandidateSeedSalt = 0x63616E6469646174ULL;  // "candidat"

// OpenCV's SIFT on a registration image: the doubled base octave's 6 Gaussian and 5 DoG float
// levels (~4 x 11 x 4 bytes per input pixel) and the upper octaves (1/3 more), plus slack.
constexpr double kSiftBytesPerWorkPixel = 250.0;

// Below this the decoded-pixel cache and one render tile do not fit.
constexpr double kMinMemoryBudgetMb = 64.0;

// The decoded-pixel cache: the input strips of the busiest row of tiles
// (ComposeRowBandMegabytes) with slack for the cache's eviction order, so that no strip is
// decoded twice while the compositor sweeps down the canvas; at most a quarter of the budget,
// the rest is the compositor's working set. Caching more gains nothing: each input strip is
// needed by two consecutive rows of tiles at most.
constexpr double kCacheSlack = 1.25;
constexpr double kMinCacheMb = 16.0;
constexpr double kMaxCacheBudgetFraction = 0.25;
// The full-resolution codes decoded for registration are kept for compositing (no second
// decode, no cache look-ups: ~14 % of the time at 20 MP) only while all of them take at most
// this share of the budget: they are held through registration and compositing, on top of
// both stages' peaks (at the default 1 GB: up to 128 MB, e.g. 7 x 3.8 MP RGB; not
// 7 x 8.6 MP, whose 181 MB would take the 20 MP stitch from ~287 000 to ~460 000 KiB of peak RSS).
constexpr double kKeepCodesBudgetFraction = 1.0 / 8.0;
// Share of the budget for the seam stage's previews (MakePreview), held from loading to
// compositing.
constexpr double kPreviewBudgetFraction = 1.0 / 16.0;
// Share of the budget for the registration stage's images in flight.
constexpr double kLoadBudgetFraction = 0.25;

// What a panorama's output may inherit from one of its inputs.
struct InputMetadata {
  std::vector<std::pair<std::string, std::string>> text;  // LoadImageResult::metadata
  std::vector<ImageAttribute> attributes;                 // LoadImageResult::attributes
  int channels = 0;
};

// The output's metadata: the reference image's copied attributes (LoadImageResult::metadata
// and ::attributes), and who made the file (replacing the input's Software). No timestamp of
// our own, so that outputs stay byte-identical across runs. The ICC profile is the reference
// image's when it fits the panorama's colours (the compositor makes RGB of grey mixed with
// RGB): no colour is converted, so images with other profiles are shown as if they had it,
// which the warning says.
void SetPanoramaMetadata(StitchPanorama* pano,
                         const std::vector<std::string>& paths,
                         const std::vector<InputMetadata>& inputs) {
  const std::vector<int>& members = pano->images;
  const int reference =
      members[static_cast<std::size_t>(pano->alignment.reference_image) < members.size()
                  ? pano->alignment.reference_image
                  : 0];
  const InputMetadata& ref = inputs[reference];
  pano->metadata = ref.text;
  std::erase_if(pano->metadata,
                [](const auto& attribute) { return attribute.first == "Software"; });
  pano->metadata.emplace_back("Software", "convexstitch");
  pano->attributes = ref.attributes;
  std::erase_if(pano->attributes,
                [](const ImageAttribute& attribute) { return attribute.name == "Software"; });

  // Distinct profiles (bytes; empty = none) in order of first appearance, with their images.
  const auto profile_of = [&inputs](int i) {
    const ImageAttribute* icc = FindAttribute(inputs[i].attributes, kIccProfileAttribute);
    return icc == nullptr ? std::vector<unsigned char>() : icc->value;
  };
  std::vector<std::pair<std::vector<unsigned char>, std::vector<int>>> profiles;
  bool grey_only = true;
  for (int i : members) {
    grey_only = grey_only && inputs[i].channels <= 2;
    std::vector<unsigned char> profile = profile_of(i);
    auto found = std::find_if(profiles.begin(), profiles.end(),
                              [&profile](const auto& p) { return p.first == profile; });
    if (found == profiles.end()) {
      profiles.emplace_back(std::move(profile), std::vector<int>{i});
    } else {
      found->second.push_back(i);
    }
  }
  const std::vector<unsigned char> ref_profile = profile_of(reference);
  const auto describe = [](const std::vector<unsigned char>& profile) {
    if (profile.empty()) return std::string("no ICC profile");
    const std::string description = DescribeIccProfile(profile).description;
    return "ICC profile " + (description.empty() ? "" : "'" + description + "' ") + "(" +
           std::to_string(profile.size()) + " bytes)";
  };
  if (!ref_profile.empty()) {
    const std::string colour_space = DescribeIccProfile(ref_profile).colour_space;
    const char* panorama_space = grey_only ? "GRAY" : "RGB";
    if (colour_space == panorama_space) {
      pano->icc_profile_image = reference;
    } else {
      std::erase_if(pano->attributes, [](const ImageAttribute& attribute) {
        return attribute.name == kIccProfileAttribute;
      });
      pano->warnings.push_back("the reference image " + paths[reference] + " has an " +
                               describe(ref_profile) + " for " + colour_space +
                               " data but the panorama is " + (grey_only ? "grey" : "RGB") +
                               "; the panorama carries no ICC profile");
    }
  }
  pano->icc_profiles_differ = profiles.size() > 1;
  if (pano->icc_profiles_differ) {
    std::string list;
    for (const auto& [profile, images] : profiles) {
      list += list.empty() ? "" : "; ";
      list += describe(profile) + ":";
      for (int i : images) list += " " + paths[i];
    }
    pano->warnings.push_back(
        "the images of this panorama have different colour profiles (" + list +
        "); no colours are converted and the panorama carries the reference image's (" +
        paths[reference] + ": " +
        describe(pano->icc_profile_image >= 0 ? ref_profile : std::vector<unsigned char>()) + ")");
  }
}

// SIFT sees [0, 1] quantized to 8 bits: an HDR (float) image whose highlights exceed 1 would
// saturate. Scale it so that its 99th percentile sample maps to kHdrFeatureWhite (values are
// only used for detection; the image itself keeps its range).
constexpr double kHdrFeaturePercentile = 0.99;
constexpr float kHdrFeatureWhite = 0.9f;
void ExposeForFeatures(Image* work) {
  if (work->pixels.empty()) return;
  std::vector<float> samples = work->pixels;
  const auto nth =
      samples.begin() +
      static_cast<std::ptrdiff_t>(kHdrFeaturePercentile * static_cast<double>(samples.size() - 1));
  std::nth_element(samples.begin(), nth, samples.end());
  if (!(*nth > 1.0f) || !std::isfinite(*nth)) return;
  const float scale = kHdrFeatureWhite / *nth;
  for (float& v : work->pixels) v *= scale;
}

// Union-find over image indices.
int Find(std::vector<int>* parent, int i) {
  while ((*parent)[i] != i) i = (*parent)[i] = (*parent)[(*parent)[i]];
  return i;
}

}  // namespace

std::string_view PairSelectionToString(PairSelection selection) {
  switch (selection) {
    case PairSelection::kAllPairs:
      return "all-pairs";
    case PairSelection::kCandidates:
      return "candidates";
  }
  return "unknown";
}

bool StitchOptions::Validate(std::string* why) const {
  const auto fail = [why](const char* text) {
    if (why != nullptr) *why = text;
    return false;
  };
  if (!(work_megapixels > 0.0)) return fail("StitchOptions::work_megapixels must be > 0");
  if (!(max_input_megapixels >= 0.0 && std::isfinite(max_input_megapixels))) {
    return fail("StitchOptions::max_input_megapixels must be finite and >= 0");
  }
  if (match_neighbors < 0) return fail("StitchOptions::match_neighbors must be >= 0");
  if (match_candidates < 0) return fail("StitchOptions::match_candidates must be >= 0");
  if (match_candidates > 0) {
    CandidatePairOptions candidates = candidate_pairs;
    candidates.num_candidates = match_candidates;
    candidates.num_threads = std::max(num_threads, 1);
    if (!candidates.Validate(why)) return false;
  }
  if (!(min_pair_confidence >= 0.0)) return fail("StitchOptions::min_pair_confidence must be >= 0");
  if (!(max_megapixels > 0.0)) return fail("StitchOptions::max_megapixels must be > 0");
  if (num_threads < 1) return fail("StitchOptions::num_threads must be >= 1");
  if (!(memory_budget_mb >= kMinMemoryBudgetMb)) {
    return fail("StitchOptions::memory_budget_mb must be >= 64");
  }
  return features.Validate(why) && matching.Validate(why) && estimation.Validate(why) &&
         alignment.Validate(why) && compose.Validate(why);
}

StitchResult Stitch(const std::vector<std::string>& image_paths,
                    const StitchOptions& options,
                    const StitchProgress& progress,
                    const StitchSinkFactory& sinks) {
  std::string why;
  CONVEXSTITCH_CHECK(options.Validate(&why), why);
  CONVEXSTITCH_CHECK(options.mask_paths.empty() || options.mask_paths.size() == image_paths.size(),
                     "StitchOptions::mask_paths must be empty or have one entry per image (" +
                         std::to_string(options.mask_paths.size()) + " for " +
                         std::to_string(image_paths.size()) + " images)");
  const auto report = [&progress](const std::string& stage, int done, int total) {
    if (progress) progress(stage, done, total);
  };
  StitchResult result;
  const int n = static_cast<int>(image_paths.size());
  result.inputs.resize(n);
  for (int i = 0; i < n; ++i) result.inputs[i].path = image_paths[i];
  if (n < 2) {
    result.status = Status::kInvalidInput;
    result.message = "need at least 2 images, got " + std::to_string(n);
    return result;
  }

  // 1-2. Load at full resolution, detect features on a registration-resolution copy.
  auto start = Clock::now();
  std::vector<LoadedImage> images(n);
  std::vector<std::string> load_errors(n);
  std::vector<std::vector<std::string>> load_warnings(n);
  std::vector<char> decoded_in_strips(n, 0);  // char: written from several threads.
  // Per input, the metadata that its panorama's output inherits if it is the reference image.
  std::vector<InputMetadata> input_metadata(n);
  int loaded_count = 0;
  report("load+features", 0, n);
  // The decoded-pixel cache (compositing reads the inputs through it) also gives the sizes
  // that bound the registration stage's memory: per image in flight its full-resolution file
  // codes, then (after they are freed) SIFT's pyramids; as many images at once as fit the
  // budget. Loading reads no pixels through the cache; it is sized for each panorama's
  // compositing once its canvas is known (ImageSourceCache::SetMaxMegabytes).
  ImageSourceCache cache(kMinCacheMb);
  // The sources opened here are the ones compositing reads later.
  std::vector<ImageSourceCache::OpenResult> file_sources(n);
  const double load_share_mb = kLoadBudgetFraction * options.memory_budget_mb;
  double largest_load_mb = 0.0, all_codes_mb = 0.0, all_previews_mb = 0.0;
  bool all_integer = true;
  for (int i = 0; i < n; ++i) {
    file_sources[i] = cache.Open(image_paths[i]);
    if (!file_sources[i].ok()) continue;  // LoadImage reports it below.
    const ImageSource& source = *file_sources[i].source;
    const double pixels = double(source.width_px()) * source.height_px();
    // Over the input limits: LoadImage refuses it from its header below; it must not shape the
    // memory plan of the images that are used.
    if ((options.max_input_megapixels > 0.0 && pixels / 1e6 > options.max_input_megapixels) ||
        source.channels() > kMaxChannels) {
      continue;
    }
    const double work_pixels = std::min(pixels, options.work_megapixels * 1e6);
    const double sample_bytes =
        static_cast<double>(BytesPerSample(source.format())) * source.channels();
    // In flight per image: its codes at full resolution (twice with an EXIF rotation), or the
    // bounded strips of an image too large for the load share (LoadImageOptions::
    // max_decode_megabytes), then (after they are freed) SIFT's pyramids.
    const double decode_mb = std::min(2.0 * sample_bytes * pixels / 1e6, load_share_mb);
    largest_load_mb =
        std::max(largest_load_mb, std::max(decode_mb, kSiftBytesPerWorkPixel * work_pixels / 1e6));
    all_codes_mb += sample_bytes * pixels / 1e6;
    all_previews_mb += sample_bytes * work_pixels / 4.0 / 1e6;
    all_integer = all_integer && source.format() != PixelFormat::kFloat32;
  }
  // When every input's codes fit their share of the budget, the load stage keeps them (as
  // decoded for registration) and compositing reads them from memory: no second decode of
  // every file and no cache look-ups. Otherwise compositing reads through the cache.
  const bool keep_codes =
      all_integer && all_codes_mb <= kKeepCodesBudgetFraction * options.memory_budget_mb;
  // The seam stage's previews are kept while they fit their share (at the default: ~140
  // previews of 8-bit RGB at 0.45 MB); beyond, the seam images come from the inputs again.
  const bool keep_previews = all_previews_mb <= kPreviewBudgetFraction * options.memory_budget_mb;
  // Images in flight: as many as fit a quarter of the budget (SIFT's pyramids are ~150 MB per
  // 0.6 MP registration image; OpenCV parallelizes inside each detection). At the default
  // budget that is one: measured on 7 x 3.8 MP, 0.15 s slower than two and 120 MB less peak.
  const int load_threads = std::clamp(
      static_cast<int>(load_share_mb / std::max(largest_load_mb, 1.0)), 1, options.num_threads);
  // Each image in flight decodes within its part of the share: whole when that fits (every
  // camera image at the default budget), else in strips reduced as they arrive, so that a
  // 400 MP scan or a large TIFF never needs its full resolution in memory.
  const double decode_bound_mb = load_share_mb / load_threads;
  internal::ParallelFor(n, load_threads, [&](int i) {
    // Decoded and downscaled in the file's sample type: the full-resolution pixels exist only
    // as codes (3 bytes per pixel for 8-bit RGB), and are freed before SIFT allocates its
    // pyramids, so the two never coexist. Compositing reads them again through the cache.
    LoadImageOptions load;
    load.max_megapixels = options.work_megapixels;
    load.keep_full_resolution = keep_codes;
    load.max_input_megapixels = options.max_input_megapixels;
    load.max_decode_megabytes = decode_bound_mb;
    LoadImageResult loaded = LoadImage(image_paths[i], load);
    if (!loaded.ok()) {
      load_errors[i] = loaded.message;
      return;
    }
    images[i].codes = std::move(loaded.full_resolution);
    load_warnings[i] = std::move(loaded.warnings);
    decoded_in_strips[i] = loaded.decoded_in_strips;
    input_metadata[i] = {std::move(loaded.metadata), std::move(loaded.attributes),
                         loaded.image.channels};
    Image work = std::move(loaded.image);
    // The preview holds the image's own values: for float images, before the exposure that
    // detection sees; otherwise after detection (below), so that it is not allocated among
    // SIFT's transient buffers, where it kept the heap from shrinking back (peak RSS on the
    // 20 MP set: 287 000 or 304 000 KiB from run to run, against 287 000 after).
    if (work.source_format == PixelFormat::kFloat32) {
      if (keep_previews) images[i].preview = MakePreview(work);
      ExposeForFeatures(&work);
    }
    const ImageSize full_size = loaded.full_size;
    Image work_mask;  // Empty: no mask.
    const std::string mask_path = options.mask_paths.empty() ? "" : options.mask_paths[i];
    if (!mask_path.empty()) {
      const LoadImageResult mask = LoadImage(mask_path);
      if (!mask.ok()) {
        load_errors[i] = "mask " + mask_path + ": " + mask.message;
        return;
      }
      if (mask.image.width_px != full_size.width_px ||
          mask.image.height_px != full_size.height_px) {
        load_errors[i] = "mask " + mask_path + " is " + std::to_string(mask.image.width_px) + "x" +
                         std::to_string(mask.image.height_px) + " px but the image is " +
                         std::to_string(full_size.width_px) + "x" +
                         std::to_string(full_size.height_px) + " px";
        return;
      }
      // Channel 0 only (DetectFeatures reads no other), resized like the image; the area
      // average of a 0/1 mask is then thresholded at 0.5 by DetectFeatures.
      Image channel0 = Image::Zeros(mask.image.width_px, mask.image.height_px, 1);
      for (std::size_t p = 0; p < channel0.pixels.size(); ++p) {
        channel0.pixels[p] = mask.image.pixels[p * static_cast<std::size_t>(mask.image.channels)];
      }
      work_mask = ResizeImage(channel0, work.width_px, work.height_px);
    }
    DetectFeaturesResult detected = DetectFeatures(work, work_mask, options.features);
    if (!detected.ok()) {
      load_errors[i] = "feature detection failed: " + detected.message;
      return;
    }
    const double sx = double(full_size.width_px) / work.width_px;
    const double sy = double(full_size.height_px) / work.height_px;
    for (Point2& p : detected.features.keypoints_px) p = ToFullResolution(p, sx, sy);
    images[i].features = std::move(detected.features);
    images[i].size = full_size;
    if (keep_previews && !images[i].preview) images[i].preview = MakePreview(work);
  });
  for (int i = 0; i < n; ++i) {
    StitchInputReport& in = result.inputs[i];
    in.warnings = std::move(load_warnings[i]);
    in.decoded_in_strips = decoded_in_strips[i] != 0;
    if (!load_errors[i].empty()) {
      in.reason = load_errors[i];
      continue;
    }
    ++loaded_count;
    in.size = images[i].size;
    in.num_features = images[i].features.size();
  }
  report("load+features", n, n);
  result.timings.push_back({"load+features", SecondsSince(start)});
  ReleaseFreedMemory();
  if (loaded_count < 2) {
    result.status = Status::kIoError;
    result.message = "fewer than 2 readable images (" + std::to_string(loaded_count) + " of " +
                     std::to_string(n) + ")";
    return result;
  }

  // 3. The pairs to match: all (within the match_neighbors window), unless that is more than
  // match_candidates per loaded image; then Brown & Lowe's candidates (within the window).
  start = Clock::now();
  const auto in_window = [&options](int a, int b) {
    return options.match_neighbors == 0 || b - a <= options.match_neighbors;
  };
  // How many pairs the window holds, counted in O(n) (enumerating them is quadratic).
  long long window_pairs = 0;
  if (options.match_neighbors == 0) {
    window_pairs = static_cast<long long>(loaded_count) * (loaded_count - 1) / 2;
  } else {
    std::vector<int> loaded_before(n + 1, 0);  // Loaded images among [0, i).
    for (int i = 0; i < n; ++i) loaded_before[i + 1] = loaded_before[i] + load_errors[i].empty();
    for (int a = 0; a < n; ++a) {
      if (!load_errors[a].empty()) continue;
      const int last = static_cast<int>(
          std::min<long long>(n - 1, static_cast<long long>(a) + options.match_neighbors));
      window_pairs += loaded_before[last + 1] - loaded_before[a + 1];
    }
  }
  std::vector<std::pair<int, int>> pair_list;
  if (options.match_candidates == 0 ||
      window_pairs <= static_cast<long long>(loaded_count) * options.match_candidates) {
    result.pair_selection = PairSelection::kAllPairs;
    for (int a = 0; a < n; ++a) {
      if (!load_errors[a].empty()) continue;
      for (int b = a + 1; b < n && in_window(a, b); ++b) {
        if (!load_errors[b].empty()) continue;
        pair_list.emplace_back(a, b);
      }
    }
  } else {
    result.pair_selection = PairSelection::kCandidates;
    std::vector<const ImageFeatures*> features(n, nullptr);
    for (int i = 0; i < n; ++i) {
      if (load_errors[i].empty()) features[i] = &images[i].features;
    }
    CandidatePairOptions candidates = options.candidate_pairs;
    candidates.num_candidates = options.match_candidates;
    candidates.num_threads = options.num_threads;
    candidates.kd_forest.seed = DeriveSeed(options.seed, kCandidateSeedSalt);
    for (const auto& [a, b] : SelectCandidatePairs(features, candidates)) {
      if (in_window(a, b)) pair_list.emplace_back(a, b);
    }
    result.timings.push_back({"candidate-pairs", SecondsSince(start)});
    start = Clock::now();
  }

  // 4. Match the pairs and estimate their homographies, in parallel, one output slot per pair.
  const int num_pairs = static_cast<int>(pair_list.size());
  std::vector<StitchPairReport> pair_reports(num_pairs);
  std::vector<PairMatches> pair_matches(num_pairs);
  report("match", 0, num_pairs);
  internal::ParallelFor(num_pairs, options.num_threads, [&](int k) {
    const auto [a, b] = pair_list[k];
    StitchPairReport& rep = pair_reports[k];
    rep.image_a = a;
    rep.image_b = b;
    // The kd-forest's trees get a seed per pair, like the estimator: results do not depend
    // on the order or thread the pairs run in.
    MatchOptions matching = options.matching;
    matching.kd_forest.seed =
        DeriveSeed(options.seed ^ kMatcherSeedSalt, static_cast<std::uint64_t>(a),
                   static_cast<std::uint64_t>(b));
    const std::vector<FeatureMatch> matches =
        MatchFeatures(images[a].features, images[b].features, matching);
    rep.num_matches = static_cast<int>(matches.size());
    Points2 src, dst;
    src.reserve(matches.size());
    dst.reserve(matches.size());
    for (const FeatureMatch& m : matches) {
      src.push_back(images[a].features.keypoints_px[m.index1]);
      dst.push_back(images[b].features.keypoints_px[m.index2]);
    }
    HomographyEstimationOptions estimation = options.estimation;
    // A seed per pair: results do not depend on the order or thread the pairs run in.
    estimation.lo_ransac.seed =
        DeriveSeed(options.seed, static_cast<std::uint64_t>(a), static_cast<std::uint64_t>(b));
    estimation.image1 = images[a].size;
    if (src.size() < 4) {
      rep.reason = "too few matches (" + std::to_string(src.size()) + ")";
      return;
    }
    const RobustHomographyResult h = EstimateHomography(src, dst, estimation);
    rep.num_inliers = h.num_inliers;
    // Brown & Lowe 2007, Sec. 3.2: confidence of a pair from its inlier count.
    rep.confidence = h.num_inliers / (8.0 + 0.3 * rep.num_matches);
    if (!h.ok()) {
      rep.reason = h.message;
    } else if (rep.confidence < options.min_pair_confidence) {
      rep.reason = "confidence " + std::to_string(rep.confidence) + " below " +
                   std::to_string(options.min_pair_confidence);
    } else {
      rep.accepted = true;
      PairMatches& pm = pair_matches[k];
      pm.image_a = a;
      pm.image_b = b;
      pm.H_b_from_a = h.H_dst_from_src;
      pm.num_matches = rep.num_matches;
      pm.confidence = rep.confidence;
      for (size_t i = 0; i < src.size(); ++i) {
        if (!h.inlier_mask[i]) continue;
        pm.inliers_a.push_back(src[i]);
        pm.inliers_b.push_back(dst[i]);
      }
    }
  });
  report("match", num_pairs, num_pairs);
  result.pairs = pair_reports;
  result.timings.push_back({"match+pairwise", SecondsSince(start)});

  // 5. Connected components of the accepted pairs (deterministic: ordered by lowest index).
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  for (int k = 0; k < num_pairs; ++k) {
    if (!pair_reports[k].accepted) continue;
    parent[Find(&parent, pair_list[k].first)] = Find(&parent, pair_list[k].second);
  }
  std::map<int, std::vector<int>> by_root;
  for (int i = 0; i < n; ++i) {
    if (load_errors[i].empty()) by_root[Find(&parent, i)].push_back(i);
  }
  std::vector<std::vector<int>> components;
  for (auto& [root, members] : by_root) {
    if (members.size() >= 2) {
      components.push_back(members);
    } else {
      result.inputs[members[0]].reason = "no accepted overlap with any other image";
    }
  }
  std::sort(components.begin(), components.end());
  if (components.empty()) {
    result.status = Status::kNoConsensus;
    result.message = "no pair of images overlaps with enough confidence";
    return result;
  }

  // 6-8. Per component: align, guard every warp, compose.
  for (size_t c = 0; c < components.size(); ++c) {
    StitchPanorama pano;
    pano.name = c == 0 ? "" : "." + std::to_string(c);
    std::vector<int> members = components[c];
    // Dropping an image whose warp fails the guard may disconnect the rest; iterate.
    for (int attempt = 0; attempt < 8 && members.size() >= 2; ++attempt) {
      start = Clock::now();
      std::map<int, int> local;
      for (size_t i = 0; i < members.size(); ++i) local[members[i]] = static_cast<int>(i);
      std::vector<ImageSize> sizes;
      for (int i : members) sizes.push_back(result.inputs[i].size);
      std::vector<PairMatches> local_pairs;
      for (int k = 0; k < num_pairs; ++k) {
        if (!pair_reports[k].accepted) continue;
        const auto ia = local.find(pair_list[k].first), ib = local.find(pair_list[k].second);
        if (ia == local.end() || ib == local.end()) continue;
        PairMatches pm = pair_matches[k];
        pm.image_a = ia->second;
        pm.image_b = ib->second;
        local_pairs.push_back(std::move(pm));
      }
      pano.alignment = AlignImages(sizes, local_pairs, options.alignment);
      result.timings.push_back({"align", SecondsSince(start)});
      if (!pano.alignment.ok()) break;
      // Every image's final warp must be plausible over its own frame.
      std::vector<int> dropped;
      if (pano.alignment.model == MotionModel::kPlanar) {
        for (size_t i = 0; i < members.size(); ++i) {
          const auto corners = ImageCorners(sizes[i].width_px, sizes[i].height_px);
          if (!MapsConvexPolygonToConvex(pano.alignment.cameras[i].H_ref_from_image, corners)) {
            dropped.push_back(static_cast<int>(i));
          }
        }
      }
      if (dropped.empty()) break;
      std::vector<int> kept;
      for (size_t i = 0; i < members.size(); ++i) {
        if (std::find(dropped.begin(), dropped.end(), static_cast<int>(i)) != dropped.end()) {
          result.inputs[members[i]].reason =
              "dropped: its global warp maps its frame to a non-convex or flipped region";
        } else {
          kept.push_back(members[i]);
        }
      }
      members = kept;
    }
    pano.images = members;
    if (!members.empty()) SetPanoramaMetadata(&pano, image_paths, input_metadata);
    if (members.size() < 2 || !pano.alignment.ok()) {
      pano.status_message = members.size() < 2 ? "fewer than 2 images left after the guard"
                                               : "alignment failed: " + pano.alignment.message;
      result.panoramas.push_back(std::move(pano));
      continue;
    }

    PanoramaMapping& mapping = pano.mapping;
    mapping.model = pano.alignment.model;
    mapping.cameras = pano.alignment.cameras;
    for (int i : members) mapping.image_sizes.push_back(result.inputs[i].size);
    if (mapping.model == MotionModel::kPlanar) {
      mapping.projection = ProjectionKind::kPlane;
      mapping.scale = 1.0;
    } else {
      mapping.projection = options.projection.value_or(ProjectionKind::kSpherical);
      std::vector<double> focals;
      for (const ImageCamera& cam : mapping.cameras) focals.push_back(cam.focal_px);
      std::nth_element(focals.begin(), focals.begin() + focals.size() / 2, focals.end());
      mapping.scale = focals[focals.size() / 2];
    }
    if (options.projection && mapping.model == MotionModel::kPlanar &&
        *options.projection != ProjectionKind::kPlane) {
      pano.status_message = "the planar model supports only the plane projection";
      result.panoramas.push_back(std::move(pano));
      continue;
    }
    const CanvasResult canvas = ComputeCanvas(mapping);
    if (!canvas.ok()) {
      pano.status_message = "canvas: " + canvas.message;
      result.panoramas.push_back(std::move(pano));
      continue;
    }
    const double canvas_mp = double(canvas.bounds.width_px) * double(canvas.bounds.height_px) / 1e6;
    if (canvas_mp > options.max_megapixels) {
      pano.status_message = "canvas of " + std::to_string(canvas.bounds.width_px) + " x " +
                            std::to_string(canvas.bounds.height_px) + " px (" +
                            std::to_string(canvas_mp) + " MP) exceeds the budget of " +
                            std::to_string(options.max_megapixels) + " MP";
      result.panoramas.push_back(std::move(pano));
      continue;
    }
    start = Clock::now();
    // The inputs again, at full resolution: kept codes, or through a cache bounded by the
    // memory budget.
    std::vector<const ImageSource*> inputs, previews;
    std::string open_error;
    for (int i : members) {
      const ImageSourceCache::OpenResult& opened = file_sources[i];
      if (!opened.ok()) {
        open_error = opened.message;
      } else if (opened.source->width_px() != result.inputs[i].size.width_px ||
                 opened.source->height_px() != result.inputs[i].size.height_px) {
        open_error = image_paths[i] + ": the file changed while stitching";
      }
      if (!open_error.empty()) break;
      previews.push_back(images[i].preview.get());
      inputs.push_back(images[i].codes ? static_cast<const ImageSource*>(images[i].codes.get())
                                       : opened.source.get());
    }
    if (!open_error.empty()) {
      pano.status_message = "compositing failed: " + open_error;
      pano.composed.status = Status::kIoError;
      pano.composed.message = open_error;
      result.panoramas.push_back(std::move(pano));
      continue;
    }
    const ComposeOptions& compose = options.compose;
    ThreadPool pool(std::max(options.num_threads, 1));
    ComposeResources resources{&pool, options.memory_budget_mb};
    // The compositor's budget is what the kept codes or the cache leave. The cache's size
    // comes from the layout of the smallest compositor budget it may leave (a smaller budget
    // never means fewer input rows per row of tiles: more levels per tile, wider margins).
    double inputs_mb = keep_codes ? all_codes_mb : kMinCacheMb;
    if (!keep_codes) {
      const double max_cache_mb = kMaxCacheBudgetFraction * options.memory_budget_mb;
      resources.memory_budget_mb = options.memory_budget_mb - max_cache_mb;
      inputs_mb =
          std::clamp(kCacheSlack * ComposeRowBandMegabytes(inputs, mapping, canvas.bounds, compose,
                                                           resources.memory_budget_mb,
                                                           ImageSourceCache::kStripRows),
                     kMinCacheMb, std::max(kMinCacheMb, max_cache_mb));
    }
    cache.SetMaxMegabytes(inputs_mb);
    pano.inputs_mb = inputs_mb;
    pano.inputs_kept = keep_codes;
    resources.memory_budget_mb = options.memory_budget_mb - inputs_mb;
    report("compose", static_cast<int>(c), static_cast<int>(components.size()));
    PanoramaSink* sink = sinks ? sinks(pano) : nullptr;
    MemoryPanoramaSink memory;
    const double decoded_before_mb = cache.DecodedMegabytes();
    pano.composed = Compose(inputs, mapping, canvas.bounds, compose, resources,
                            sink ? sink : &memory, previews);
    pano.inputs_decoded_mb = cache.DecodedMegabytes() - decoded_before_mb;
    if (sink == nullptr && pano.composed.ok()) pano.composed.panorama = std::move(memory.image);
    result.timings.push_back({"compose", SecondsSince(start)});
    if (!pano.composed.ok()) {
      pano.status_message = "compositing failed: " + pano.composed.message;
    } else {
      pano.rendered = true;
      pano.status_message = "ok";
      for (int i : members) result.inputs[i].used = true;
    }
    result.panoramas.push_back(std::move(pano));
  }

  const bool any = std::any_of(result.panoramas.begin(), result.panoramas.end(),
                               [](const StitchPanorama& p) { return p.rendered; });
  if (any) {
    result.status = Status::kOk;
    result.message = "ok";
  } else {
    result.status = Status::kNoConsensus;
    result.message = "no panorama could be rendered: " + result.panoramas.front().status_message;
  }
  return result;
}

bool PairSelectionFromString(std::string_view name, PairSelection* selection) {
  return internal::EnumFromName(name, {PairSelection::kAllPairs, PairSelection::kCandidates},
                                &PairSelectionToString, selection);
}

}  // namespace convexstitch
