// Figure writing on top of PLplot 5.15 (cairo drivers): line/point series with error bars on one
// panel or a rows x cols grid of panels, written as PNG, SVG and/or PDF.
//
// Used for gamma versus Theta/Theta_t (points with 95 % interval error bars, flagged points drawn
// hollow) and for vertical profiles (quantity on x, z/d on y, several curves per panel, log axes).
// Units are not interpreted: they go into the axis labels exactly as the caller writes them.
// Label text may use UTF-8 and PLplot's escapes ("#u" superscript, "#d" subscript, "#gh" theta),
// so a literal '#' must be written "##".
//
// Look: white background, black axes and text; colours from kPlotPalette (Okabe-Ito 2008,
// colour-blind safe); filled circles for points, open circles for hollow (flagged) points.
//
// WriteFigure is thread-safe: PLplot keeps global state, so calls are serialized internally.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"

namespace splash::core {

struct PlotRgb {
  uint8_t r = 0, g = 0, b = 0;
  bool operator==(const PlotRgb&) const = default;
};

// Series colours in order: blue, vermillion, bluish green, reddish purple, orange, sky blue,
// black, yellow (Okabe & Ito 2008, "Color Universal Design").
inline constexpr std::array<PlotRgb, 8> kPlotPalette = {{{0, 114, 178},
                                                         {213, 94, 0},
                                                         {0, 158, 115},
                                                         {204, 121, 167},
                                                         {230, 159, 0},
                                                         {86, 180, 233},
                                                         {0, 0, 0},
                                                         {240, 228, 66}}};

// One curve or point set. Coordinates are in the caller's data units (linear even on log axes).
// The legend shows a line sample for kLine/kLinePoints and a marker for kPoints/kLinePoints; the
// marker is open when every point is hollow, so x = y = {NaN}, hollow = {true} makes a legend-only
// "flagged" entry.
struct PlotSeries {
  enum class Style { kLine, kPoints, kLinePoints };

  std::string label{};                 // legend text; "" keeps the series out of the legend
  std::vector<double> x{}, y{};        // same size; a point with a non-finite x or y is skipped and
                                       // breaks the line there
  std::vector<double> y_lo{}, y_hi{};  // vertical error bar ends: both empty or both x.size()
  std::vector<double> x_lo{}, x_hi{};  // horizontal error bar ends: both empty or both x.size()
                                       // (a non-finite end skips that point's bar)
  Style style = Style::kLinePoints;
  std::vector<bool> hollow{};  // empty, or x.size(): true draws that point's marker open
  int colour = -1;             // kPlotPalette index; -1: next palette colour (counted per panel
                               // over its series with colour -1)
  int line_style = 1;          // PLplot pllsty pattern 1..8 (1 solid, 2.. dashed/dotted)
  double line_width = 2.0;     // line and marker-outline width [PLplot width units, about pt]
  double marker_scale = 1.0;   // marker size relative to the default (0.9 text heights across)
};

enum class LegendPosition { kTopRight, kTopLeft, kBottomRight, kBottomLeft };

// One set of axes. Ranges are in data units; on a log axis both ends must be > 0.
struct PlotPanel {
  std::string title{}, x_label{}, y_label{};
  bool log_x = false, log_y = false;
  // Fixed axis ranges (lo < hi). Without one, the range covers the finite data including error
  // bar ends and reference lines, plus a 5 % margin (in log10 units on a log axis).
  std::optional<std::pair<double, double>> x_range{}, y_range{};
  std::vector<PlotSeries> series{};
  bool legend = true;  // drawn only when a series has a label
  LegendPosition legend_position = LegendPosition::kTopRight;
  std::vector<double> x_zero_lines{};  // vertical grey dashed reference lines at these x (e.g. 0)
  std::vector<double> y_zero_lines{};  // horizontal reference lines at these y
};

struct FigureOptions {
  int rows = 1, cols = 1;               // panel grid, filled row by row from the top left
  int width_px = 900, height_px = 650;  // PNG size [px]; SVG/PDF page size [pt]
  std::string title{};                  // figure title above all panels ("" = none)
  std::vector<std::string> formats = {"png", "svg"};  // any of "png", "svg", "pdf"

  // kInvalidArgument naming the field: rows/cols < 1, size outside 64..10000 px, no format,
  // an unknown or repeated format.
  Status Validate() const;
};

// Writes `stem` + ".png" / ".svg" / ".pdf" for each requested format (the stem keeps any dots:
// "out/gamma.v2" gives "out/gamma.v2.png"). Panels fill the grid row by row.
//
// Everything is validated before PLplot is called. Each file is rendered to a temporary name in
// the destination folder; only when all formats rendered are they renamed to their final names,
// so on failure no new file is left behind and existing files are untouched (except in the rare
// case that a rename fails midway: files already renamed by this call are then removed, and the
// versions they replaced are lost).
//
// Errors: kInvalidArgument for bad options (FigureOptions::Validate), an empty panel list, more
// panels than rows * cols, a vector whose size does not match x (names the panel, the series
// label and the field), a colour or line style out of range, a reversed or non-finite axis
// range, a non-positive value on a log axis (names panel, series, field and index); kData for a
// panel without a single finite point; kIo naming the path when the folder is missing or not
// writable or the renderer fails; kRuntime when a PLplot cairo driver is not installed.
Status WriteFigure(const std::filesystem::path& stem, const FigureOptions& options,
                   std::span<const PlotPanel> panels);

}  // namespace splash::core
