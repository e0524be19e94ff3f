#include "html_report.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>

#include "convexstitch/io/files.h"
#include "html_writer.h"

namespace convexstitch::cli {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using html::Escape;
using html::Fixed;

// Match graph geometry (SVG user units): nodes on a circle in input order, which is the order
// of the images in a panorama of a sorted folder, so neighbours in the panorama are neighbours
// on the circle.
constexpr double kGraphMinRadius = 120.0;
constexpr double kGraphNodeSpacing = 70.0;  // Arc length between neighbouring nodes.
constexpr double kGraphMargin = 90.0;       // Room for the labels around the circle.
constexpr double kNodeRadius = 9.0;
constexpr double kMinEdgeWidth = 1.0, kMaxEdgeWidth = 7.0;
// Node fill per panorama (cycled).
constexpr const char* kPanoramaColours[] = {"#42a5f5", "#ffb300", "#ab47bc",
                                            "#26a69a", "#ef5350", "#8d6e63"};

std::string Text(const Json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
}

double Number(const Json& j, const char* key, double fallback = 0.0) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : fallback;
}

bool Flag(const Json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_boolean() && it->get<bool>();
}

const Json& Array(const Json& j, const char* key) {
  static const Json kEmpty = Json::array();
  const auto it = j.find(key);
  return it != j.end() && it->is_array() ? *it : kEmpty;
}

std::string StatusBadge(const std::string& status) {
  const std::string css = status == "ok" || status == "agree" ? "ok"
                          : status == "warn"                  ? "warn"
                                                              : "failed";
  return "<span class=\"status " + css + "\">" + Escape(status) + "</span>";
}

std::string FileName(const std::string& path) {
  const std::string name = fs::path(path).filename().string();
  return name.empty() ? path : name;
}

// `target` relative to the folder of `page` (absolute where there is no relative path).
std::string RelativeTo(const std::string& target, const std::string& page) {
  std::error_code ec;
  const fs::path folder = fs::absolute(page, ec).parent_path();
  const fs::path relative = fs::absolute(target, ec).lexically_relative(folder);
  return relative.empty() ? fs::absolute(target, ec).string() : relative.string();
}

std::string CommandLineSection(const std::vector<std::string>& command_line,
                               const std::string& version) {
  std::string text = "convexstitch";
  for (const std::string& arg : command_line) {
    const bool plain = !arg.empty() && arg.find_first_not_of(
                                           "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                           "0123456789-_./=,:+") == std::string::npos;
    text += " " + (plain ? arg : "'" + arg + "'");
  }
  return "<h2>Options used</h2><pre class=\"command\">" + Escape(text) +
         "</pre><p class=\"muted\">program version " + Escape(version) + "</p>\n";
}

// ---------------------------------------------------------------------------------------------
// stitch

std::string PanoramaFigure(const Json& pano, size_t k, const std::string& page_path) {
  const std::string output = Text(pano, "output");
  std::string figure = "<figure class=\"panorama\">";
  std::string uri, error;
  if (!output.empty() && html::ThumbnailDataUri(output, kHtmlThumbnailSidePx, &uri, &error)) {
    figure += "<a href=\"" + Escape(html::HrefForPath(RelativeTo(output, page_path))) +
              "\"><img class=\"thumb\" alt=\"panorama " + std::to_string(k) + "\" src=\"" + uri +
              "\"></a>";
  } else if (!output.empty()) {
    figure += "<p class=\"muted\">no thumbnail: " + Escape(error) + "</p>";
  }
  figure += "<figcaption><table>";
  const auto row = [&figure](const std::string& name, const std::string& value_html) {
    figure += "<tr><th>" + name + "</th><td>" + value_html + "</td></tr>";
  };
  row("panorama", std::to_string(k) + (output.empty() ? " (not written)" : ": " + Escape(output)));
  if (Flag(pano, "rendered")) {
    row("size", std::to_string(static_cast<long long>(Number(pano, "width"))) + " &times; " +
                    std::to_string(static_cast<long long>(Number(pano, "height"))) + " px");
  }
  row("images", std::to_string(Array(pano, "images").size()));
  row("model", Escape(Text(pano, "model")));
  row("projection", Escape(Text(pano, "projection")));
  row("why this model", Escape(Text(pano, "model_reason")));
  row("RMS error", Fixed(Number(pano, "rms_error_final_px"), 3) + " px");
  if (!Text(pano, "message").empty()) row("message", Escape(Text(pano, "message")));
  for (const Json& warning : Array(pano, "warnings")) {
    if (warning.is_string()) row("warning", Escape(warning.get<std::string>()));
  }
  return figure + "</table></figcaption></figure>\n";
}

// Nodes: every input (left-out ones grey); edges: accepted pairs (solid, width by inliers) and
// rejected pairs with matches (dashed, the reason in the <title>).
std::string MatchGraphSvg(const Json& report) {
  const Json& inputs = Array(report, "inputs");
  const Json& pairs = Array(report, "pairs");
  const int n = static_cast<int>(inputs.size());
  std::vector<int> panorama_of(inputs.size(), -1);
  const Json& panoramas = Array(report, "panoramas");
  for (size_t k = 0; k < panoramas.size(); ++k) {
    for (const Json& image : Array(panoramas[k], "images")) {
      if (image.is_number_integer() && image.get<int>() >= 0 && image.get<int>() < n) {
        panorama_of[image.get<int>()] = static_cast<int>(k);
      }
    }
  }
  const double radius = std::max(kGraphMinRadius, kGraphNodeSpacing * n / (2 * std::numbers::pi));
  const double size = 2 * (radius + kGraphMargin);
  const auto position = [&](int i) {
    // From the top, clockwise; one image: the centre.
    const double angle = 2 * std::numbers::pi * i / std::max(1, n) - std::numbers::pi / 2;
    return std::pair<double, double>(size / 2 + (n > 1 ? radius * std::cos(angle) : 0.0),
                                     size / 2 + (n > 1 ? radius * std::sin(angle) : 0.0));
  };
  double max_inliers = 1.0;
  for (const Json& p : pairs) max_inliers = std::max(max_inliers, Number(p, "inliers"));
  std::string svg = "<svg class=\"match-graph\" width=\"" + Fixed(size, 0) + "\" height=\"" +
                    Fixed(size, 0) + "\" viewBox=\"0 0 " + Fixed(size, 0) + " " + Fixed(size, 0) +
                    "\" role=\"img\">";
  for (const Json& p : pairs) {
    const int a = static_cast<int>(Number(p, "a", -1)), b = static_cast<int>(Number(p, "b", -1));
    if (a < 0 || b < 0 || a >= n || b >= n) continue;
    const bool accepted = Flag(p, "accepted");
    if (!accepted && Number(p, "matches") <= 0) continue;  // No overlap found: no edge.
    const auto [xa, ya] = position(a);
    const auto [xb, yb] = position(b);
    const double width = accepted ? kMinEdgeWidth + (kMaxEdgeWidth - kMinEdgeWidth) *
                                                        Number(p, "inliers") / max_inliers
                                  : kMinEdgeWidth;
    const std::string title =
        FileName(Text(inputs[a], "path")) + " \xE2\x80\x93 " + FileName(Text(inputs[b], "path")) +
        ": " + std::to_string(static_cast<long long>(Number(p, "matches"))) + " matches, " +
        std::to_string(static_cast<long long>(Number(p, "inliers"))) + " inliers" +
        (accepted ? std::string(", accepted") : ", rejected: " + Text(p, "reason"));
    svg += std::string("<line class=\"edge ") + (accepted ? "accepted" : "rejected") + "\" x1=\"" +
           Fixed(xa, 1) + "\" y1=\"" + Fixed(ya, 1) + "\" x2=\"" + Fixed(xb, 1) + "\" y2=\"" +
           Fixed(yb, 1) + "\" stroke-width=\"" + Fixed(width, 1) + "\"><title>" + Escape(title) +
           "</title></line>";
  }
  for (int i = 0; i < n; ++i) {
    const auto [x, y] = position(i);
    const bool used = Flag(inputs[i], "used");
    const int k = panorama_of[i];
    const std::string fill = k >= 0 ? kPanoramaColours[k % std::size(kPanoramaColours)] : "#bbb";
    const std::string path = Text(inputs[i], "path");
    const std::string title =
        path + (used ? std::string() : " (left out: " + Text(inputs[i], "reason") + ")") +
        (k >= 0 ? ", panorama " + std::to_string(k) : std::string());
    // Labels go outwards: left of the left half's nodes, right of the right half's.
    const bool left = x < size / 2 - 1;
    svg += std::string("<g class=\"node") + (used ? "" : " unused") + "\"><title>" + Escape(title) +
           "</title><circle cx=\"" + Fixed(x, 1) + "\" cy=\"" + Fixed(y, 1) + "\" r=\"" +
           Fixed(kNodeRadius, 0) + "\" fill=\"" + fill + "\"/><text x=\"" +
           Fixed(x + (left ? -1 : 1) * (kNodeRadius + 3), 1) + "\" y=\"" + Fixed(y + 4, 1) +
           "\" text-anchor=\"" + (left ? "end" : "start") + "\">" + Escape(FileName(path)) +
           "</text></g>";
  }
  return svg + "</svg>\n";
}

std::string LeftOutSection(const Json& report) {
  std::string rows;
  int count = 0;
  for (const Json& in : Array(report, "inputs")) {
    if (Flag(in, "used")) continue;
    ++count;
    rows += "<tr class=\"left-out\"><td>" + Escape(Text(in, "path")) + "</td><td>" +
            Escape(Text(in, "reason")) + "</td></tr>";
  }
  if (count == 0) return "<h2>Images left out</h2><p>none</p>\n";
  return "<h2>Images left out (" + std::to_string(count) +
         ")</h2><table class=\"left-out\"><thead><tr><th>image</th><th>reason</th></tr></thead>"
         "<tbody>" +
         rows + "</tbody></table>\n";
}

std::string WarningsSection(const Json& report) {
  std::string items;
  for (const Json& in : Array(report, "inputs")) {
    for (const Json& w : Array(in, "warnings")) {
      if (w.is_string()) items += "<li>" + Escape(w.get<std::string>()) + "</li>";
    }
  }
  return items.empty() ? std::string() : "<h2>Warnings</h2><ul>" + items + "</ul>\n";
}

std::string TimingSection(const Json& report) {
  std::vector<std::pair<std::string, double>> stages;
  for (const Json& t : Array(report, "timings_s")) {
    stages.emplace_back(Text(t, "stage"), Number(t, "seconds"));
  }
  std::string section;
  if (!stages.empty()) {
    section += "<h2>Time per stage</h2>" + html::BarChartSvg(stages, "s", "timings") + "\n";
  }
  std::vector<std::pair<std::string, double>> memory;
  if (report.contains("peak_rss_mb"))
    memory.emplace_back("peak RSS", Number(report, "peak_rss_mb"));
  const auto plan = report.find("memory_plan");
  if (plan != report.end() && plan->is_object() && Number(*plan, "budget_mb") > 0) {
    memory.emplace_back("memory budget", Number(*plan, "budget_mb"));
  }
  const Json& panoramas = Array(report, "panoramas");
  for (size_t k = 0; k < panoramas.size(); ++k) {
    if (panoramas[k].contains("estimated_compose_mb")) {
      memory.emplace_back("compose " + std::to_string(k) + " (est.)",
                          Number(panoramas[k], "estimated_compose_mb"));
    }
  }
  if (!memory.empty()) {
    section += "<h2>Peak memory</h2>" + html::BarChartSvg(memory, "MB", "memory") + "\n";
  }
  return section;
}

// ---------------------------------------------------------------------------------------------
// compare

struct DifferenceTile {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // Pixel rectangle [x0, x1) x [y0, y1).
  float max_error = 0.0f;
  int max_x = 0, max_y = 0;
};

// Per pixel, the largest |a - b| over the channels.
Image DifferenceMagnitude(const Image& a, const Image& b) {
  Image d = Image::Zeros(a.width_px, a.height_px, 1);
  const int channels = std::min(a.channels, b.channels);
  for (int y = 0; y < a.height_px; ++y) {
    for (int x = 0; x < a.width_px; ++x) {
      float m = 0.0f;
      for (int c = 0; c < channels; ++c) {
        const float e = std::fabs(a.at(x, y, c) - b.at(x, y, c));
        m = std::isfinite(e) ? std::max(m, e) : std::numeric_limits<float>::infinity();
      }
      d.at(x, y) = m;
    }
  }
  return d;
}

// The heat map: each thumbnail pixel shows the largest difference of the pixels it covers (a
// one-pixel difference stays visible), on the scale [0, scale].
Image HeatMap(const Image& magnitude, float scale) {
  const int side = std::max(magnitude.width_px, magnitude.height_px);
  const double f =
      side > kHtmlThumbnailSidePx ? static_cast<double>(side) / kHtmlThumbnailSidePx : 1.0;
  const int w = std::max(1, static_cast<int>(std::ceil(magnitude.width_px / f)));
  const int h = std::max(1, static_cast<int>(std::ceil(magnitude.height_px / f)));
  Image heat = Image::Zeros(w, h, 3, PixelFormat::kUInt8);
  for (int ty = 0; ty < h; ++ty) {
    for (int tx = 0; tx < w; ++tx) {
      float m = 0.0f;
      const int x1 = std::min(magnitude.width_px, static_cast<int>(std::ceil((tx + 1) * f)));
      const int y1 = std::min(magnitude.height_px, static_cast<int>(std::ceil((ty + 1) * f)));
      for (int y = static_cast<int>(ty * f); y < y1; ++y) {
        for (int x = static_cast<int>(tx * f); x < x1; ++x) m = std::max(m, magnitude.at(x, y));
      }
      unsigned char rgb[3];
      html::HeatColour(scale > 0 ? m / scale : 0.0, rgb);
      for (int c = 0; c < 3; ++c) heat.at(tx, ty, c) = rgb[c] / 255.0f;
    }
  }
  return heat;
}

std::vector<DifferenceTile> LargestDifferenceTiles(const Image& magnitude) {
  std::vector<DifferenceTile> tiles;
  const int w = magnitude.width_px, h = magnitude.height_px;
  for (int gy = 0; gy < kHtmlDifferenceGrid; ++gy) {
    for (int gx = 0; gx < kHtmlDifferenceGrid; ++gx) {
      DifferenceTile t{.x0 = w * gx / kHtmlDifferenceGrid,
                       .y0 = h * gy / kHtmlDifferenceGrid,
                       .x1 = w * (gx + 1) / kHtmlDifferenceGrid,
                       .y1 = h * (gy + 1) / kHtmlDifferenceGrid};
      if (t.x1 <= t.x0 || t.y1 <= t.y0) continue;
      t.max_x = t.x0;
      t.max_y = t.y0;
      for (int y = t.y0; y < t.y1; ++y) {
        for (int x = t.x0; x < t.x1; ++x) {
          if (magnitude.at(x, y) > t.max_error) {
            t.max_error = magnitude.at(x, y);
            t.max_x = x;
            t.max_y = y;
          }
        }
      }
      if (t.max_error > 0.0f) tiles.push_back(t);
    }
  }
  // Largest first; ties in grid order (stable): the same list on every run.
  std::stable_sort(
      tiles.begin(), tiles.end(),
      [](const DifferenceTile& l, const DifferenceTile& r) { return l.max_error > r.max_error; });
  if (tiles.size() > static_cast<size_t>(kHtmlTopDifferenceTiles)) {
    tiles.resize(kHtmlTopDifferenceTiles);
  }
  return tiles;
}

std::string ColourBarSvg(double scale) {
  constexpr int kStops = 11;
  std::string svg =
      "<svg class=\"colour-bar\" width=\"380\" height=\"44\" role=\"img\"><defs>"
      "<linearGradient id=\"heat\" x1=\"0\" x2=\"1\" y1=\"0\" y2=\"0\">";
  for (int i = 0; i < kStops; ++i) {
    const double t = static_cast<double>(i) / (kStops - 1);
    svg += "<stop offset=\"" + Fixed(t, 2) + "\" stop-color=\"" + html::HeatColourHex(t) + "\"/>";
  }
  svg +=
      "</linearGradient></defs><rect x=\"30\" y=\"4\" width=\"320\" height=\"16\" "
      "fill=\"url(#heat)\" stroke=\"#888\"/>";
  for (int i = 0; i <= 4; ++i) {
    const double t = i / 4.0;
    svg += "<text x=\"" + Fixed(30 + 320 * t, 0) + "\" y=\"36\" text-anchor=\"middle\">" +
           html::Fixed(scale * t, scale * t < 0.01 && i > 0 ? 5 : 3) + "</text>";
  }
  return svg + "</svg>";
}

std::string ImageFigure(const Image* image, const std::string& caption, const char* css_class) {
  std::string uri, error;
  std::string figure = "<figure>";
  if (image != nullptr && !image->empty() &&
      html::JpegDataUri(html::ThumbnailRgb(*image, kHtmlThumbnailSidePx), &uri, &error)) {
    figure += std::string("<img class=\"thumb ") + css_class + "\" alt=\"" + Escape(caption) +
              "\" src=\"" + uri + "\">";
  } else if (!error.empty()) {
    figure += "<p class=\"muted\">" + Escape(error) + "</p>";
  }
  return figure + "<figcaption>" + Escape(caption) + "</figcaption></figure>\n";
}

std::string JsonNumberText(const Json& j, const char* key, int digits) {
  const auto it = j.find(key);
  if (it == j.end()) return "";
  if (it->is_number()) return Fixed(it->get<double>(), digits);
  return it->is_string() ? Escape(it->get<std::string>()) : Escape(it->dump());
}

// The start of a command's page up to its message: title and heading with the JSON's status,
// then its message when there is one.
std::string PageHead(const std::string& command, const Json& json) {
  const std::string status = Text(json, "status");
  std::string page = html::PageStart("convexstitch " + command + ": " + status);
  page += "<h1>convexstitch " + command + " " + StatusBadge(status) + "</h1>\n";
  if (!Text(json, "message").empty()) {
    page += "<p class=\"message\">" + Escape(Text(json, "message")) + "</p>\n";
  }
  return page;
}

}  // namespace

std::string StitchHtmlPage(const Json& report,
                           const std::string& page_path,
                           const std::vector<std::string>& command_line) {
  std::string page = PageHead("stitch", report);
  const Json& inputs = Array(report, "inputs");
  if (!inputs.empty()) {
    const size_t used = std::count_if(inputs.begin(), inputs.end(),
                                      [](const Json& in) { return Flag(in, "used"); });
    page += "<p>" + std::to_string(used) + " of " + std::to_string(inputs.size()) +
            " images used; " + std::to_string(Array(report, "pairs").size()) +
            " candidate pairs (" + Escape(Text(report, "pair_selection")) + ").</p>\n";
  }
  const Json& panoramas = Array(report, "panoramas");
  page += "<h2>Panoramas (" + std::to_string(panoramas.size()) + ")</h2>\n";
  if (panoramas.empty()) page += "<p>none</p>\n";
  for (size_t k = 0; k < panoramas.size(); ++k) page += PanoramaFigure(panoramas[k], k, page_path);
  if (!inputs.empty()) {
    page +=
        "<h2>Match graph</h2><p class=\"muted\">Images on a circle in input order; solid: "
        "accepted pairs (width by inliers), dashed: rejected pairs with matches (hover for "
        "the reason); grey: images left out.</p>\n" +
        MatchGraphSvg(report);
    page += LeftOutSection(report);
  }
  page += WarningsSection(report);
  page += TimingSection(report);
  page += CommandLineSection(command_line, Text(report, "version"));
  return page + html::PageEnd();
}

std::string BatchHtmlPage(const Json& summary, const std::vector<std::string>& command_line) {
  const Json& folders = Array(summary, "folders");
  std::vector<size_t> order(folders.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  // Failures first, each group in folder order.
  std::stable_sort(order.begin(), order.end(), [&folders](size_t l, size_t r) {
    return !Flag(folders[l], "ok") && Flag(folders[r], "ok");
  });
  const int failed = static_cast<int>(Number(summary, "num_failed"));
  std::string page = html::PageStart("convexstitch batch " + Text(summary, "root"));
  page += "<h1>convexstitch batch " + StatusBadge(failed == 0 ? "ok" : "failed") + "</h1>\n";
  page += "<p>" + Escape(Text(summary, "root")) + ": " + std::to_string(folders.size()) +
          " folders, " + std::to_string(failed) +
          " failed. Click a header to sort; a folder's name opens its page.</p>\n";
  page +=
      "<table id=\"folders\"><thead><tr><th class=\"sortable\">folder</th>"
      "<th class=\"sortable\">status</th><th class=\"sortable\">panoramas</th>"
      "<th class=\"sortable\">images used</th><th class=\"sortable\">images offered</th>"
      "<th class=\"sortable\">time (s)</th><th class=\"sortable\">result</th></tr></thead>"
      "<tbody>\n";
  for (const size_t i : order) {
    const Json& f = folders[i];
    const bool ok = Flag(f, "ok");
    const std::string name = Text(f, "folder");
    const std::string stem = Text(f, "stem");  // The page is OUTDIR/<stem>.html.
    const auto num_cell = [&f](const char* key, int digits) {
      const double v = Number(f, key);
      return "<td class=\"num\" data-v=\"" + Fixed(v, digits) + "\">" + Fixed(v, digits) + "</td>";
    };
    page += std::string("<tr class=\"folder ") + (ok ? "ok" : "failed") + "\"><td data-v=\"" +
            Escape(name) + "\"><a href=\"" + Escape(html::HrefForPath(stem + ".html")) + "\">" +
            Escape(name) + "</a></td><td data-v=\"" + (ok ? "1" : "0") + "\">" +
            StatusBadge(ok ? "ok"
                           : "exit " + std::to_string(static_cast<int>(Number(f, "exit_code")))) +
            "</td>" + num_cell("panoramas", 0) + num_cell("images_used", 0) +
            num_cell("images_offered", 0) + num_cell("seconds", 2) + "<td data-v=\"" +
            Escape(Text(f, "summary")) + "\">" + Escape(Text(f, "summary")) + "</td></tr>\n";
  }
  page += "</tbody></table>\n";
  // Sorting: a click on a header sorts by that column (again: reversed); "#sort-N" in the URL
  // sorts by column N when the page loads. data-v holds each cell's sort key.
  page +=
      "<script>\n"
      "function sortBy(c){var t=document.getElementById('folders'),b=t.tBodies[0],"
      "r=Array.from(b.rows),d=t.dataset.col==c&&t.dataset.dir=='asc'?'desc':'asc';"
      "r.sort(function(x,y){var p=x.cells[c].dataset.v,q=y.cells[c].dataset.v,"
      "v=isNaN(p)||isNaN(q)?p.localeCompare(q):p-q;return d=='asc'?v:-v});"
      "r.forEach(function(e){b.appendChild(e)});t.dataset.col=c;t.dataset.dir=d}\n"
      "document.querySelectorAll('#folders th').forEach(function(h,i){"
      "h.addEventListener('click',function(){sortBy(i)})});\n"
      "var m=location.hash.match(/^#sort-(\\d+)$/);if(m)sortBy(+m[1]);"
      "document.body.dataset.ready='1';\n"
      "</script>\n";
  page += CommandLineSection(command_line, Text(summary, "version"));
  return page + html::PageEnd();
}

std::string CompareHtmlPage(const Json& result,
                            const Image* a,
                            const Image* b,
                            const std::vector<std::string>& command_line) {
  std::string page = PageHead("compare", result);
  const auto side = [&result](const char* key) {
    const auto it = result.find(key);
    if (it == result.end() || !it->is_object()) return std::string(key);
    return std::string(key) + ": " + Text(*it, "path") + " (" +
           std::to_string(static_cast<long long>(Number(*it, "width"))) + " x " +
           std::to_string(static_cast<long long>(Number(*it, "height"))) + ", " +
           std::to_string(static_cast<long long>(Number(*it, "channels"))) + " channels)";
  };
  page += "<h2>Images</h2>\n" + ImageFigure(a, side("a"), "a") + ImageFigure(b, side("b"), "b");
  if (a != nullptr && b != nullptr && Flag(result, "same_size")) {
    const Image magnitude = DifferenceMagnitude(*a, *b);
    float scale = 0.0f;
    for (const float v : magnitude.pixels) {
      if (std::isfinite(v)) scale = std::max(scale, v);
    }
    std::string uri, error;
    page += "<h2>Difference</h2><figure>";
    if (html::JpegDataUri(HeatMap(magnitude, scale), &uri, &error)) {
      page += "<img class=\"thumb heat\" alt=\"difference heat map\" src=\"" + uri + "\">";
    } else {
      page += "<p class=\"muted\">" + Escape(error) + "</p>";
    }
    page += "<figcaption>largest |A &minus; B| over the channels per pixel; scale:<br>" +
            ColourBarSvg(scale) + "</figcaption></figure>\n";
    page += "<h2>Statistics</h2><table class=\"stats\">";
    const std::pair<const char*, int> stats[] = {{"failing_samples", 0}, {"failing_percent", 4},
                                                 {"warning_samples", 0}, {"warning_percent", 4},
                                                 {"max_error", 6},       {"mean_error", 6},
                                                 {"rms_error", 6},       {"psnr_db", 2}};
    for (const auto& [key, digits] : stats) {
      page += "<tr><th>" + std::string(key) + "</th><td class=\"num\">" +
              JsonNumberText(result, key, digits) + "</td></tr>";
    }
    const Json& at = Array(result, "max_error_at");
    if (at.size() == 3) {
      page += "<tr><th>max_error_at (x, y, channel)</th><td class=\"num\">" +
              Escape(at[0].dump() + ", " + at[1].dump() + ", " + at[2].dump()) + "</td></tr>";
    }
    page += "</table>\n";
    const std::vector<DifferenceTile> tiles = LargestDifferenceTiles(magnitude);
    page += "<h2>Largest differences</h2>";
    if (tiles.empty()) {
      page += "<p>none: the images are identical.</p>\n";
    } else {
      page += "<p class=\"muted\">the tiles of a " + std::to_string(kHtmlDifferenceGrid) +
              " &times; " + std::to_string(kHtmlDifferenceGrid) +
              " grid with the largest differences</p><table class=\"tiles\"><thead><tr>"
              "<th>tile (x0, y0) &ndash; (x1, y1)</th><th>max difference</th><th>at (x, y)</th>"
              "</tr></thead><tbody>";
      for (const DifferenceTile& t : tiles) {
        page += "<tr class=\"tile\"><td>(" + std::to_string(t.x0) + ", " + std::to_string(t.y0) +
                ") &ndash; (" + std::to_string(t.x1) + ", " + std::to_string(t.y1) +
                ")</td><td class=\"num\">" + Fixed(t.max_error, 6) + "</td><td>(" +
                std::to_string(t.max_x) + ", " + std::to_string(t.max_y) + ")</td></tr>";
      }
      page += "</tbody></table>\n";
    }
  }
  page += CommandLineSection(command_line, Text(result, "version"));
  return page + html::PageEnd();
}

bool WriteHtmlPage(const std::string& path, const std::string& page, std::string* error) {
  return WriteFileAtomically(path, page, error) == Status::kOk;
}

}  // namespace convexstitch::cli
