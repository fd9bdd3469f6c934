#include "core/plot.h"

#include <plplot/plplot.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <mutex>
#include <numbers>
#include <system_error>

#include "core/atomic_file.h"
#include "core/check.h"

namespace splash::core {
namespace {

// PLplot keeps its streams and handlers in process-global state: one figure at a time.
std::mutex g_plplot_mutex;

// cmap0 layout of every stream.
constexpr PLINT kColBackground = 0;
constexpr PLINT kColForeground = 1;
constexpr PLINT kColReference = 2;
constexpr PLINT kColSeries0 = 3;

constexpr double kMarginFraction = 0.05;    // auto range: 5 % of the span on each side
constexpr double kMarkerRadius = 0.45;      // marker radius at marker_scale 1 [character heights]
constexpr const char* kFilledMarker = "●";  // legend glyphs, sized like the markers
constexpr const char* kHollowMarker = "○";

struct AxisRange {
  double lo = 0, hi = 1;  // in plot coordinates (log10 of the data on a log axis)
};

std::string PanelName(size_t i, const PlotPanel& p) {
  return p.title.empty() ? fmt::format("panels[{}]", i)
                         : fmt::format("panels[{}] \"{}\"", i, p.title);
}

std::string SeriesName(size_t i, size_t j, const PlotPanel& p) {
  return fmt::format("{} series[{}] \"{}\"", PanelName(i, p), j, p.series[j].label);
}

double ToPlot(double v, bool log) { return log ? std::log10(v) : v; }

bool PointFinite(const PlotSeries& s, size_t k) {
  return std::isfinite(s.x[k]) && std::isfinite(s.y[k]);
}

// Sizes, indices, widths; then positivity on log axes for every value that will be drawn.
Status ValidateSeries(size_t i, size_t j, const PlotPanel& p) {
  const PlotSeries& s = p.series[j];
  const size_t n = s.x.size();
  const std::pair<const char*, const std::vector<double>*> fields[] = {
      {"y", &s.y}, {"y_lo", &s.y_lo}, {"y_hi", &s.y_hi}, {"x_lo", &s.x_lo}, {"x_hi", &s.x_hi}};
  for (const auto& [name, v] : fields) {
    const bool optional = std::string_view(name) != "y";
    if (v->size() != n && !(optional && v->empty())) {
      return Fail(ErrorCode::kInvalidArgument, "{}: {} has {} values but x has {}",
                  SeriesName(i, j, p), name, v->size(), n);
    }
  }
  for (const auto& [lo, hi] : {std::pair{"y_lo", "y_hi"}, std::pair{"x_lo", "x_hi"}}) {
    const bool has_lo = !(lo[0] == 'y' ? s.y_lo : s.x_lo).empty();
    const bool has_hi = !(lo[0] == 'y' ? s.y_hi : s.x_hi).empty();
    if (has_lo != has_hi) {
      return Fail(ErrorCode::kInvalidArgument, "{}: {} is given without {}", SeriesName(i, j, p),
                  has_lo ? lo : hi, has_lo ? hi : lo);
    }
  }
  if (!s.hollow.empty() && s.hollow.size() != n) {
    return Fail(ErrorCode::kInvalidArgument, "{}: hollow has {} values but x has {}",
                SeriesName(i, j, p), s.hollow.size(), n);
  }
  if (s.colour < -1 || s.colour >= static_cast<int>(kPlotPalette.size())) {
    return Fail(ErrorCode::kInvalidArgument, "{}: colour {} is not -1 or a palette index 0..{}",
                SeriesName(i, j, p), s.colour, kPlotPalette.size() - 1);
  }
  if (s.line_style < 1 || s.line_style > 8) {
    return Fail(ErrorCode::kInvalidArgument, "{}: line_style {} is outside 1..8",
                SeriesName(i, j, p), s.line_style);
  }
  if (!(s.line_width > 0 && s.line_width < 100) || !(s.marker_scale > 0 && s.marker_scale < 100)) {
    return Fail(ErrorCode::kInvalidArgument, "{}: line_width and marker_scale must be in (0, 100)",
                SeriesName(i, j, p));
  }
  const std::pair<const char*, const std::vector<double>*> log_fields[] = {
      {"x", &s.x}, {"x_lo", &s.x_lo}, {"x_hi", &s.x_hi},
      {"y", &s.y}, {"y_lo", &s.y_lo}, {"y_hi", &s.y_hi}};
  for (const auto& [name, v] : log_fields) {
    const bool is_x = name[0] == 'x';
    if (!(is_x ? p.log_x : p.log_y)) continue;
    for (size_t k = 0; k < v->size(); ++k) {
      if (PointFinite(s, k) && std::isfinite((*v)[k]) && (*v)[k] <= 0) {
        return Fail(ErrorCode::kInvalidArgument,
                    "{}: {}[{}] = {} is not positive on the log {} axis", SeriesName(i, j, p), name,
                    k, (*v)[k], is_x ? 'x' : 'y');
      }
    }
  }
  return Ok();
}

// Checks one axis' fixed range and reference lines, then returns the plot range.
Result<AxisRange> AxisFor(size_t i, const PlotPanel& p, bool is_x) {
  const bool log = is_x ? p.log_x : p.log_y;
  const char axis = is_x ? 'x' : 'y';
  for (double v : is_x ? p.x_zero_lines : p.y_zero_lines) {
    if (!std::isfinite(v) || (log && v <= 0)) {
      return Fail(ErrorCode::kInvalidArgument, "{}: {}_zero_lines value {} is not {}",
                  PanelName(i, p), axis, v, log ? "positive on a log axis" : "finite");
    }
  }
  if (const auto& fixed = is_x ? p.x_range : p.y_range) {
    const auto [lo, hi] = *fixed;
    if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi) || (log && lo <= 0)) {
      return Fail(ErrorCode::kInvalidArgument, "{}: {}_range [{}, {}] must be finite, increasing{}",
                  PanelName(i, p), axis, lo, hi, log ? " and positive (log axis)" : "");
    }
    return AxisRange{ToPlot(lo, log), ToPlot(hi, log)};
  }
  double lo = INFINITY, hi = -INFINITY;
  auto take = [&](double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, ToPlot(v, log));
    hi = std::max(hi, ToPlot(v, log));
  };
  for (const PlotSeries& s : p.series) {
    const auto& v = is_x ? s.x : s.y;
    const auto& v_lo = is_x ? s.x_lo : s.y_lo;
    const auto& v_hi = is_x ? s.x_hi : s.y_hi;
    for (size_t k = 0; k < s.x.size(); ++k) {
      if (!PointFinite(s, k)) continue;
      take(v[k]);
      if (!v_lo.empty()) take(v_lo[k]), take(v_hi[k]);
    }
  }
  for (double v : is_x ? p.x_zero_lines : p.y_zero_lines) take(v);
  if (!(lo <= hi)) {
    return Fail(ErrorCode::kData, "{}: no finite point to plot", PanelName(i, p));
  }
  if (hi - lo <= 1e-12 * std::max(1.0, std::abs(lo))) {  // a single value: open a window around it
    const double half = log ? 0.5 : std::max(0.1 * std::abs(lo), 1.0);
    lo -= half, hi += half;
  }
  const double margin = kMarginFraction * (hi - lo);
  return AxisRange{lo - margin, hi + margin};
}

// Ends the stream made in RenderFile (also on an exception) and restores the caller's stream.
class StreamGuard {
 public:
  explicit StreamGuard(PLINT previous) : previous_(previous) {}
  ~StreamGuard() {
    plend1();
    plsstrm(previous_);
  }
  StreamGuard(const StreamGuard&) = delete;
  StreamGuard& operator=(const StreamGuard&) = delete;

 private:
  PLINT previous_;
};

// Where one panel's data lands: plot-coordinate ranges and the marker size in them.
struct PanelGeometry {
  AxisRange xr, yr;
  bool log_x = false, log_y = false;
  double x_per_mm = 1, y_per_mm = 1;  // plot units per mm of page
  double marker_mm = 1;               // radius of a marker at marker_scale 1
};

// Markers are polygons, not font glyphs: exactly centred and independent of the fonts installed.
// A hollow marker is filled with the background so lines and error bars do not show through.
void DrawMarker(double px, double py, const PlotSeries& s, PLINT colour, bool hollow,
                const PanelGeometry& g) {
  constexpr int kVertices = 32;
  PLFLT xs[kVertices + 1], ys[kVertices + 1];
  const double r = g.marker_mm * s.marker_scale;
  for (int v = 0; v <= kVertices; ++v) {
    const double angle = 2 * std::numbers::pi * v / kVertices;
    xs[v] = px + r * g.x_per_mm * std::cos(angle);
    ys[v] = py + r * g.y_per_mm * std::sin(angle);
  }
  plcol0(hollow ? kColBackground : colour);
  plfill(kVertices, xs, ys);
  if (hollow) {
    plcol0(colour);
    plwidth(std::max(1.0, 0.75 * s.line_width));
    plline(kVertices + 1, xs, ys);
  }
}

void DrawSeries(const PlotSeries& s, PLINT colour, const PanelGeometry& g) {
  plcol0(colour);
  const size_t n = s.x.size();
  std::vector<PLFLT> a, b, c;
  auto bars = [&](const std::vector<double>& lo, const std::vector<double>& hi, bool vertical) {
    a.clear(), b.clear(), c.clear();
    for (size_t k = 0; k < n; ++k) {
      if (!PointFinite(s, k) || !std::isfinite(lo[k]) || !std::isfinite(hi[k])) continue;
      a.push_back(ToPlot(vertical ? s.x[k] : s.y[k], vertical ? g.log_x : g.log_y));
      b.push_back(ToPlot(lo[k], vertical ? g.log_y : g.log_x));
      c.push_back(ToPlot(hi[k], vertical ? g.log_y : g.log_x));
    }
    if (a.empty()) return;
    if (vertical) plerry(static_cast<PLINT>(a.size()), a.data(), b.data(), c.data());
    if (!vertical) plerrx(static_cast<PLINT>(a.size()), b.data(), c.data(), a.data());
  };
  pllsty(1);
  plwidth(std::max(1.0, 0.75 * s.line_width));
  if (!s.y_lo.empty()) bars(s.y_lo, s.y_hi, true);
  if (!s.x_lo.empty()) bars(s.x_lo, s.x_hi, false);

  if (s.style != PlotSeries::Style::kPoints) {  // one polyline per run of finite points
    pllsty(s.line_style);
    plwidth(s.line_width);
    for (size_t k = 0; k < n;) {
      a.clear(), b.clear();
      for (; k < n && PointFinite(s, k); ++k) {
        a.push_back(ToPlot(s.x[k], g.log_x)), b.push_back(ToPlot(s.y[k], g.log_y));
      }
      if (a.size() > 1) plline(static_cast<PLINT>(a.size()), a.data(), b.data());
      while (k < n && !PointFinite(s, k)) ++k;
    }
    pllsty(1);
  }
  if (s.style != PlotSeries::Style::kLine) {
    for (size_t k = 0; k < n; ++k) {
      if (!PointFinite(s, k)) continue;
      const double px = ToPlot(s.x[k], g.log_x), py = ToPlot(s.y[k], g.log_y);
      if (px < g.xr.lo || px > g.xr.hi || py < g.yr.lo || py > g.yr.hi) continue;
      DrawMarker(px, py, s, colour, !s.hollow.empty() && s.hollow[k], g);
    }
  }
}

void DrawLegend(const PlotPanel& p, const std::vector<PLINT>& colours) {
  if (!p.legend) return;
  std::vector<PLINT> opts, cols, styles, numbers, text_cols;
  std::vector<PLFLT> widths, scales;
  std::vector<const char*> text, symbols;
  for (size_t j = 0; j < p.series.size(); ++j) {
    const PlotSeries& s = p.series[j];
    if (s.label.empty()) continue;
    using Style = PlotSeries::Style;
    opts.push_back((s.style != Style::kPoints ? PL_LEGEND_LINE : 0) |
                   (s.style != Style::kLine ? PL_LEGEND_SYMBOL : 0));
    cols.push_back(colours[j]);
    styles.push_back(s.line_style);
    widths.push_back(s.line_width);
    scales.push_back(s.marker_scale);
    numbers.push_back(1);
    text_cols.push_back(kColForeground);
    text.push_back(s.label.c_str());
    const bool all_hollow = !s.hollow.empty() &&
                            std::all_of(s.hollow.begin(), s.hollow.end(), [](bool h) { return h; });
    symbols.push_back(all_hollow ? kHollowMarker : kFilledMarker);
  }
  if (text.empty()) return;
  PLINT position = PL_POSITION_INSIDE | PL_POSITION_VIEWPORT;
  const bool top = p.legend_position == LegendPosition::kTopRight ||
                   p.legend_position == LegendPosition::kTopLeft;
  const bool right = p.legend_position == LegendPosition::kTopRight ||
                     p.legend_position == LegendPosition::kBottomRight;
  position |=
      (top ? PL_POSITION_TOP : PL_POSITION_BOTTOM) | (right ? PL_POSITION_RIGHT : PL_POSITION_LEFT);
  PLFLT legend_w = 0, legend_h = 0;
  pllegend(&legend_w, &legend_h, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX, position, 0.02,
           0.02, 0.08, kColBackground, kColForeground, 1, 0, 0, static_cast<PLINT>(text.size()),
           opts.data(), 1.0, 0.9, 2.0, 0.0, text_cols.data(), text.data(), nullptr, nullptr,
           nullptr, nullptr, cols.data(), styles.data(), widths.data(), cols.data(), scales.data(),
           numbers.data(), symbols.data());
}

// Viewport of one panel in mm from the page's lower left corner.
struct Box {
  double x0, x1, y0, y1;
};

void DrawPanel(const PlotPanel& p, const Box& cell, double ht, const AxisRange& xr,
               const AxisRange& yr) {
  const double top = p.title.empty() ? 1.5 : 3.5;
  const Box vp{cell.x0 + 9.0 * ht, cell.x1 - 2.0 * ht, cell.y0 + 4.8 * ht, cell.y1 - top * ht};
  plsvpa(vp.x0, vp.x1, vp.y0, vp.y1);
  plwind(xr.lo, xr.hi, yr.lo, yr.hi);
  const PanelGeometry g{.xr = xr,
                        .yr = yr,
                        .log_x = p.log_x,
                        .log_y = p.log_y,
                        .x_per_mm = (xr.hi - xr.lo) / (vp.x1 - vp.x0),
                        .y_per_mm = (yr.hi - yr.lo) / (vp.y1 - vp.y0),
                        .marker_mm = kMarkerRadius * ht};

  plcol0(kColReference);  // reference lines below the data
  pllsty(2);
  plwidth(1.0);
  for (double v : p.x_zero_lines) {
    const PLFLT x[2] = {ToPlot(v, p.log_x), ToPlot(v, p.log_x)}, y[2] = {yr.lo, yr.hi};
    plline(2, x, y);
  }
  for (double v : p.y_zero_lines) {
    const PLFLT x[2] = {xr.lo, xr.hi}, y[2] = {ToPlot(v, p.log_y), ToPlot(v, p.log_y)};
    plline(2, x, y);
  }
  pllsty(1);

  std::vector<PLINT> colours(p.series.size());
  size_t next_auto = 0;
  for (size_t j = 0; j < p.series.size(); ++j) {
    const int c = p.series[j].colour >= 0 ? p.series[j].colour
                                          : static_cast<int>(next_auto++ % kPlotPalette.size());
    colours[j] = kColSeries0 + c;
    DrawSeries(p.series[j], colours[j], g);
  }

  plcol0(kColForeground);
  plwidth(1.0);
  const std::string xopt = p.log_x ? "bcnstl" : "bcnst", yopt = p.log_y ? "bcnstvl" : "bcnstv";
  plbox(xopt.c_str(), 0, 0, yopt.c_str(), 0, 0);
  plmtex("b", 3.2, 0.5, 0.5, p.x_label.c_str());
  plmtex("l", 6.0, 0.5, 0.5, p.y_label.c_str());
  plmtex("t", 1.5, 0.5, 0.5, p.title.c_str());
  DrawLegend(p, colours);
}

// Renders the whole figure into `file` with a PLplot cairo device. Caller holds g_plplot_mutex.
Status RenderFile(const std::filesystem::path& file, const std::filesystem::path& shown_as,
                  const char* device, const FigureOptions& o, std::span<const PlotPanel> panels,
                  const std::vector<std::pair<AxisRange, AxisRange>>& ranges) {
  PLINT errcode = 0;  // declared before the guard: plend1 may still write into them
  char errmsg[1024] = {};
  PLINT previous = 0, stream = -1;
  plgstrm(&previous);
  plmkstrm(&stream);
  if (stream < 0) return Fail(ErrorCode::kIo, "{}: no free PLplot stream", shown_as.string());
  StreamGuard guard(previous);
  plsError(&errcode, errmsg);  // PLplot's non-fatal errors land here instead of on stderr

  plsdev(device);
  plsfnam(file.c_str());
  plspage(0, 0, o.width_px, o.height_px, 0, 0);
  plscmap0n(16);
  plscolbg(255, 255, 255);
  plscol0(kColForeground, 0, 0, 0);
  plscol0(kColReference, 150, 150, 150);
  for (size_t c = 0; c < kPlotPalette.size(); ++c) {
    plscol0(kColSeries0 + static_cast<PLINT>(c), kPlotPalette[c].r, kPlotPalette[c].g,
            kPlotPalette[c].b);
  }
  plinit();
  if (errcode != 0) return Fail(ErrorCode::kIo, "{}: PLplot: {}", shown_as.string(), errmsg);
  pladv(0);

  // Text height follows the page (so PNG, SVG and PDF look alike) and shrinks in grids.
  PLFLT page_x0, page_x1, page_y0, page_y1;
  plgspa(&page_x0, &page_x1, &page_y0, &page_y1);
  const double page_w = page_x1 - page_x0, page_h = page_y1 - page_y0;
  const double grid_scale = std::clamp(1.1 * std::sqrt(1.0 / std::max(o.rows, o.cols)), 0.6, 1.0);
  const double ht = 0.0185 * std::min(page_h, page_w * 650.0 / 900.0) * grid_scale;
  plschr(ht, 1.0);

  double grid_top = page_h;
  if (!o.title.empty()) {
    grid_top -= 3.0 * ht;
    plsvpa(0, page_w, grid_top, page_h);
    plcol0(kColForeground);
    plschr(ht, 1.2);
    plmtex("t", -1.8, 0.5, 0.5, o.title.c_str());
    plschr(ht, 1.0);
  }
  const double cell_w = page_w / o.cols, cell_h = grid_top / o.rows;
  for (size_t i = 0; i < panels.size(); ++i) {
    const int r = static_cast<int>(i) / o.cols, c = static_cast<int>(i) % o.cols;
    const Box cell{c * cell_w, (c + 1) * cell_w, grid_top - (r + 1) * cell_h,
                   grid_top - r * cell_h};
    DrawPanel(panels[i], cell, ht, ranges[i].first, ranges[i].second);
  }
  if (errcode != 0) return Fail(ErrorCode::kIo, "{}: PLplot: {}", shown_as.string(), errmsg);
  return Ok();
}

const char* DeviceFor(const std::string& format) {
  if (format == "png") return "pngcairo";
  if (format == "svg") return "svgcairo";
  if (format == "pdf") return "pdfcairo";
  return nullptr;
}

// Whether PLplot has loaded the file device (a missing driver would make plinit prompt on stdin
// and then exit). Caller holds g_plplot_mutex.
bool DeviceAvailable(const char* device) {
  int n = 256;
  std::vector<PLCHAR_VECTOR> menu(n), names(n);
  PLCHAR_VECTOR* menu_ptr = menu.data();
  PLCHAR_VECTOR* names_ptr = names.data();
  plgFileDevs(&menu_ptr, &names_ptr, &n);
  for (int d = 0; d < n; ++d) {
    if (names[d] != nullptr && std::string_view(names[d]) == device) return true;
  }
  return false;
}

}  // namespace

Status FigureOptions::Validate() const {
  if (rows < 1 || cols < 1) {
    return Fail(ErrorCode::kInvalidArgument, "figure: rows ({}) and cols ({}) must be >= 1", rows,
                cols);
  }
  if (width_px < 64 || width_px > 10000 || height_px < 64 || height_px > 10000) {
    return Fail(ErrorCode::kInvalidArgument,
                "figure: width_px x height_px = {} x {} is outside 64..10000", width_px, height_px);
  }
  if (formats.empty()) return Fail(ErrorCode::kInvalidArgument, "figure: formats is empty");
  for (size_t f = 0; f < formats.size(); ++f) {
    if (DeviceFor(formats[f]) == nullptr) {
      return Fail(ErrorCode::kInvalidArgument,
                  "figure: formats[{}] \"{}\" is not one of png, svg, pdf", f, formats[f]);
    }
    if (std::find(formats.begin(), formats.begin() + f, formats[f]) != formats.begin() + f) {
      return Fail(ErrorCode::kInvalidArgument, "figure: format \"{}\" is listed twice", formats[f]);
    }
  }
  return Ok();
}

Status WriteFigure(const std::filesystem::path& stem, const FigureOptions& options,
                   std::span<const PlotPanel> panels) {
  SPLASH_RETURN_IF_ERROR(options.Validate());
  if (panels.empty()) return Fail(ErrorCode::kInvalidArgument, "{}: no panels", stem.string());
  if (panels.size() > static_cast<size_t>(options.rows) * static_cast<size_t>(options.cols)) {
    return Fail(ErrorCode::kInvalidArgument, "{}: {} panels do not fit a {} x {} grid",
                stem.string(), panels.size(), options.rows, options.cols);
  }
  std::vector<std::pair<AxisRange, AxisRange>> ranges;
  for (size_t i = 0; i < panels.size(); ++i) {
    for (size_t j = 0; j < panels[i].series.size(); ++j) {
      SPLASH_RETURN_IF_ERROR(ValidateSeries(i, j, panels[i]));
    }
    auto x = AxisFor(i, panels[i], true);
    if (!x) return tl::unexpected(x.error());
    auto y = AxisFor(i, panels[i], false);
    if (!y) return tl::unexpected(y.error());
    ranges.emplace_back(*x, *y);
  }

  const std::filesystem::path folder = stem.has_parent_path() ? stem.parent_path() : ".";
  std::error_code ec;
  if (!std::filesystem::is_directory(folder, ec)) {
    return Fail(ErrorCode::kIo, "{}: output folder {} does not exist or is not a folder",
                stem.string(), folder.string());
  }
  std::vector<std::unique_ptr<AtomicOutput>> outputs;
  try {
    std::lock_guard<std::mutex> lock(g_plplot_mutex);
    // Inputs are validated above, so a fatal PLplot error is a bug here: abort loudly.
    plsexit([](PLCHAR_VECTOR message) -> int {
      internal::CheckFailed(__FILE__, __LINE__, "PLplot exit", message ? message : "");
    });
    for (const std::string& format : options.formats) {
      if (!DeviceAvailable(DeviceFor(format))) {
        return Fail(ErrorCode::kRuntime,
                    "{}: PLplot device {} is missing (install the Debian package "
                    "plplot-driver-cairo)",
                    stem.string(), DeviceFor(format));
      }
    }
    for (const std::string& format : options.formats) {
      std::filesystem::path final_path = stem;
      final_path += "." + format;
      outputs.push_back(std::make_unique<AtomicOutput>(final_path));
      const std::filesystem::path& tmp = outputs.back()->temp_path();
      // Open the file first: PLplot retries and then exits when it cannot create it.
      if (std::FILE* f = std::fopen(tmp.c_str(), "wb")) {
        std::fclose(f);
      } else {
        return Fail(ErrorCode::kIo, "{}: cannot create a file in folder {} (not writable?)",
                    final_path.string(), folder.string());
      }
      SPLASH_RETURN_IF_ERROR(
          RenderFile(tmp, final_path, DeviceFor(format), options, panels, ranges));
      if (std::filesystem::file_size(tmp, ec) == 0 || ec) {
        return Fail(ErrorCode::kIo, "{}: PLplot wrote nothing", final_path.string());
      }
    }
  } catch (const std::exception& e) {
    return Fail(ErrorCode::kIo, "{}: writing the figure failed: {}", stem.string(), e.what());
  }
  for (size_t f = 0; f < outputs.size(); ++f) {
    Status st = outputs[f]->Commit();
    if (!st) {
      for (size_t g = 0; g < f; ++g) std::filesystem::remove(outputs[g]->final_path(), ec);
      return st;
    }
  }
  return Ok();
}

}  // namespace splash::core
