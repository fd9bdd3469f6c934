#include "core/plot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <thread>

namespace splash::core {
namespace {

namespace fs = std::filesystem;

// Pixel tolerances: lines and glyphs are antialiased, so only their cores hold the exact colour;
// the data-to-pixel mapping is derived from the drawn frame, which is itself about 1 px wide.
constexpr int kColourTol = 40;  // max per-channel difference for "this colour"
constexpr double kPositionTolPx = 3.0;

fs::path TempDir(const std::string& name) {
  auto d = fs::temp_directory_path() / ("splash_plot_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

size_t CountFiles(const fs::path& dir) {
  return static_cast<size_t>(std::distance(fs::directory_iterator(dir), {}));
}

std::string Slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

bool IsColour(const cv::Vec3b& bgr, PlotRgb c, int tol = kColourTol) {
  return std::abs(bgr[2] - c.r) <= tol && std::abs(bgr[1] - c.g) <= tol &&
         std::abs(bgr[0] - c.b) <= tol;
}

size_t CountColour(const cv::Mat& img, PlotRgb c, cv::Rect roi) {
  size_t n = 0;
  roi &= cv::Rect(0, 0, img.cols, img.rows);
  for (int r = roi.y; r < roi.y + roi.height; ++r) {
    for (int col = roi.x; col < roi.x + roi.width; ++col)
      n += IsColour(img.at<cv::Vec3b>(r, col), c);
  }
  return n;
}

// The axes frame: the first and last rows (columns) in which most pixels are dark.
struct Frame {
  double left = 0, right = 0, top = 0, bottom = 0;
  double Col(double x, double x0, double x1) const {
    return left + (x - x0) / (x1 - x0) * (right - left);
  }
  double Row(double y, double y0, double y1) const {
    return bottom - (y - y0) / (y1 - y0) * (bottom - top);
  }
};

Frame FindFrame(const cv::Mat& img) {
  auto dark = [&](int r, int c) {
    const cv::Vec3b p = img.at<cv::Vec3b>(r, c);
    return p[0] < 128 && p[1] < 128 && p[2] < 128;
  };
  std::vector<int> rows, cols;
  for (int r = 0; r < img.rows; ++r) {
    int n = 0;
    for (int c = 0; c < img.cols; ++c) n += dark(r, c);
    if (n > img.cols / 2) rows.push_back(r);
  }
  for (int c = 0; c < img.cols; ++c) {
    int n = 0;
    for (int r = 0; r < img.rows; ++r) n += dark(r, c);
    if (n > img.rows / 2) cols.push_back(c);
  }
  Frame f;
  if (rows.size() < 2 || cols.size() < 2) return f;
  f.top = rows.front(), f.bottom = rows.back(), f.left = cols.front(), f.right = cols.back();
  return f;
}

PlotPanel FixedPanel() {
  PlotPanel p;
  p.x_label = "#gh/#gh#dt#u";
  p.y_label = "#gg (m#u2#d/s#u3#d)";
  p.x_range = {{0.0, 10.0}};
  p.y_range = {{0.0, 10.0}};
  p.legend = false;  // its black box would disturb FindFrame
  return p;
}

cv::Mat WritePng(const fs::path& dir, const FigureOptions& o,
                 const std::vector<PlotPanel>& panels) {
  FigureOptions png = o;
  png.formats = {"png"};
  Status st = WriteFigure(dir / "fig", png, panels);
  EXPECT_TRUE(st) << st.error().message;
  return cv::imread((dir / "fig.png").string(), cv::IMREAD_COLOR);
}

TEST(PlotTest, PngHasRequestedSizeAndWhiteBackground) {
  auto dir = TempDir("size");
  PlotPanel p = FixedPanel();
  p.series.push_back({.label = "a", .x = {1, 2, 3}, .y = {1, 4, 9}});
  cv::Mat img = WritePng(dir, {.width_px = 640, .height_px = 480}, {p});
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 640);
  EXPECT_EQ(img.rows, 480);
  for (cv::Point c : {cv::Point(0, 0), cv::Point(639, 0), cv::Point(0, 479), cv::Point(639, 479)}) {
    EXPECT_EQ(img.at<cv::Vec3b>(c), cv::Vec3b(255, 255, 255)) << c;
  }
  const Frame f = FindFrame(img);
  EXPECT_GT(f.right - f.left, 320) << "axes frame not found";
  EXPECT_GT(f.bottom - f.top, 240) << "axes frame not found";
  EXPECT_EQ(CountFiles(dir), 1u) << "temporary file left behind";
}

TEST(PlotTest, SeriesUseTheirPaletteColours) {
  auto dir = TempDir("colour");
  PlotPanel p = FixedPanel();
  p.series.push_back({.x = {1, 9}, .y = {2, 2}, .style = PlotSeries::Style::kLine});  // auto: 0
  p.series.push_back({.x = {1, 9}, .y = {5, 5}, .style = PlotSeries::Style::kLine, .colour = 3});
  p.series.push_back({.x = {1, 9}, .y = {8, 8}, .style = PlotSeries::Style::kLine});  // auto: 1
  cv::Mat img = WritePng(dir, {}, {p});
  ASSERT_FALSE(img.empty());
  const Frame f = FindFrame(img);
  const cv::Rect all(0, 0, img.cols, img.rows);
  auto band = [&](double y) {  // a horizontal strip around data height y
    return cv::Rect(0, static_cast<int>(f.Row(y, 0, 10) - 4), img.cols, 9);
  };
  // A line from x=1 to 9 over ~700 px of axis: several hundred pixels of its colour.
  EXPECT_GT(CountColour(img, kPlotPalette[0], band(2)), 400u);
  EXPECT_GT(CountColour(img, kPlotPalette[3], band(5)), 400u);
  EXPECT_GT(CountColour(img, kPlotPalette[1], band(8)), 400u);
  EXPECT_EQ(CountColour(img, kPlotPalette[0], band(5)), 0u) << "colour 0 drawn at the wrong height";
  EXPECT_EQ(CountColour(img, kPlotPalette[2], all), 0u) << "unused palette colour appeared";
  EXPECT_EQ(CountColour(img, kPlotPalette[4], all), 0u) << "unused palette colour appeared";
}

TEST(PlotTest, ErrorBarsCoverTheirDataExtent) {
  auto dir = TempDir("errbar");
  PlotPanel p = FixedPanel();
  p.series.push_back({.x = {2.5},
                      .y = {5},
                      .y_lo = {2},
                      .y_hi = {8},
                      .style = PlotSeries::Style::kPoints,
                      .colour = 1});
  p.series.push_back({.x = {6},
                      .y = {3},
                      .x_lo = {4.5},
                      .x_hi = {9},
                      .style = PlotSeries::Style::kPoints,
                      .colour = 2});
  cv::Mat img = WritePng(dir, {}, {p});
  ASSERT_FALSE(img.empty());
  const Frame f = FindFrame(img);
  ASSERT_GT(f.right - f.left, 400);

  // Vertical bar: rows of the series colour in the bar's column.
  const int bar_col = static_cast<int>(std::lround(f.Col(2.5, 0, 10)));
  int min_row = img.rows, max_row = -1, covered = 0;
  for (int r = 0; r < img.rows; ++r) {
    bool hit = false;
    for (int c = bar_col - 2; c <= bar_col + 2; ++c)
      hit |= IsColour(img.at<cv::Vec3b>(r, c), kPlotPalette[1]);
    if (hit) min_row = std::min(min_row, r), max_row = std::max(max_row, r), ++covered;
  }
  EXPECT_NEAR(min_row, f.Row(8, 0, 10), kPositionTolPx);
  EXPECT_NEAR(max_row, f.Row(2, 0, 10), kPositionTolPx);
  EXPECT_GE(covered, max_row - min_row - 1) << "the bar has gaps";

  // Horizontal bar.
  const int bar_row = static_cast<int>(std::lround(f.Row(3, 0, 10)));
  int min_col = img.cols, max_col = -1;
  for (int c = 0; c < img.cols; ++c) {
    for (int r = bar_row - 2; r <= bar_row + 2; ++r) {
      if (IsColour(img.at<cv::Vec3b>(r, c), kPlotPalette[2])) {
        min_col = std::min(min_col, c), max_col = std::max(max_col, c);
      }
    }
  }
  EXPECT_NEAR(min_col, f.Col(4.5, 0, 10), kPositionTolPx);
  EXPECT_NEAR(max_col, f.Col(9, 0, 10), kPositionTolPx);
}

TEST(PlotTest, HollowMarkersAreOpenAndFilledAreSolid) {
  auto dir = TempDir("hollow");
  PlotPanel p = FixedPanel();
  p.series.push_back({.x = {3, 7},
                      .y = {5, 5},
                      .style = PlotSeries::Style::kPoints,
                      .hollow = {false, true},
                      .colour = 0,
                      .marker_scale = 3.0});
  cv::Mat img = WritePng(dir, {}, {p});
  ASSERT_FALSE(img.empty());
  const Frame f = FindFrame(img);
  const int row = static_cast<int>(std::lround(f.Row(5, 0, 10)));
  const int filled = static_cast<int>(std::lround(f.Col(3, 0, 10)));
  const int hollow = static_cast<int>(std::lround(f.Col(7, 0, 10)));
  const cv::Rect centre(-2, -2, 5, 5), around(-15, -15, 31, 31);
  EXPECT_EQ(CountColour(img, kPlotPalette[0], centre + cv::Point(filled, row)), 25u)
      << "filled marker is not solid at its centre";
  EXPECT_EQ(CountColour(img, kPlotPalette[0], centre + cv::Point(hollow, row)), 0u)
      << "hollow marker is filled at its centre";
  EXPECT_GT(CountColour(img, kPlotPalette[0], around + cv::Point(hollow, row)), 20u)
      << "hollow marker has no outline";
}

TEST(PlotTest, LogAxisPlacesDecadesEvenly) {
  auto dir = TempDir("log");
  PlotPanel p = FixedPanel();
  p.log_y = true;
  p.y_range = {{1.0, 1000.0}};
  p.series.push_back(
      {.x = {5}, .y = {10}, .style = PlotSeries::Style::kPoints, .colour = 5, .marker_scale = 2.0});
  cv::Mat img = WritePng(dir, {}, {p});
  ASSERT_FALSE(img.empty());
  const Frame f = FindFrame(img);
  double sum = 0;
  size_t n = 0;
  for (int r = 0; r < img.rows; ++r) {
    for (int c = 0; c < img.cols; ++c) {
      if (IsColour(img.at<cv::Vec3b>(r, c), kPlotPalette[5])) sum += r, ++n;
    }
  }
  ASSERT_GT(n, 10u);
  // y = 10 is one decade of three above the bottom.
  EXPECT_NEAR(sum / static_cast<double>(n), f.Row(1, 0, 3), kPositionTolPx);
}

TEST(PlotTest, GridPutsPanelsRowByRow) {
  auto dir = TempDir("grid");
  std::vector<PlotPanel> panels;
  for (int i = 0; i < 4; ++i) {
    PlotPanel p;
    p.title = "panel " + std::to_string(i);
    p.series.push_back({.label = "c", .x = {0, 1, 2}, .y = {0, 1, 4}, .colour = i});
    panels.push_back(p);
  }
  cv::Mat img = WritePng(dir, {.rows = 2, .cols = 2, .title = "grid"}, panels);
  ASSERT_FALSE(img.empty());
  const int w = img.cols / 2, h = img.rows / 2;
  for (int i = 0; i < 4; ++i) {
    const cv::Rect quadrant((i % 2) * w, (i / 2) * h, w, h);
    for (int j = 0; j < 4; ++j) {
      const size_t n = CountColour(img, kPlotPalette[j], quadrant);
      if (i == j) {
        EXPECT_GT(n, 100u) << "panel " << i << " missing";
      } else {
        EXPECT_EQ(n, 0u) << "colour " << j << " in quadrant " << i;
      }
    }
  }
}

TEST(PlotTest, WritesSvgAndPdf) {
  auto dir = TempDir("vector");
  PlotPanel p;
  p.series.push_back({.label = "a", .x = {1, 2}, .y = {3, 4}});
  Status st = WriteFigure(dir / "fig", {.formats = {"svg", "pdf"}}, std::vector{p});
  ASSERT_TRUE(st) << st.error().message;
  const std::string svg = Slurp(dir / "fig.svg");
  EXPECT_TRUE(svg.starts_with("<?xml") || svg.find("<svg") != std::string::npos);
  EXPECT_TRUE(Slurp(dir / "fig.pdf").starts_with("%PDF"));
  EXPECT_EQ(CountFiles(dir), 2u);
}

TEST(PlotTest, RepeatedCallsReplaceTheFile) {
  auto dir = TempDir("repeat");
  PlotPanel p;
  p.series.push_back({.x = {1, 2}, .y = {3, 4}});
  for (int width : {300, 500}) {
    ASSERT_TRUE(WriteFigure(dir / "fig", {.width_px = width, .formats = {"png"}}, std::vector{p}));
  }
  EXPECT_EQ(cv::imread((dir / "fig.png").string()).cols, 500);
  EXPECT_EQ(CountFiles(dir), 1u);
}

TEST(PlotTest, ConcurrentCallsAreSafe) {
  auto dir = TempDir("threads");
  PlotPanel p;
  p.series.push_back({.x = {1, 2, 3}, .y = {3, 1, 4}, .y_lo = {2, 0, 3}, .y_hi = {4, 2, 5}});
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int k = 0; k < 3; ++k) {
        const fs::path stem = dir / ("fig" + std::to_string(t) + "_" + std::to_string(k));
        EXPECT_TRUE(WriteFigure(stem, {.width_px = 300 + t, .formats = {"png"}}, std::vector{p}));
      }
    });
  }
  for (auto& t : threads) t.join();
  ASSERT_EQ(CountFiles(dir), 12u);
  for (int t = 0; t < 4; ++t) {
    EXPECT_EQ(cv::imread((dir / ("fig" + std::to_string(t) + "_2.png")).string()).cols, 300 + t);
  }
}

// Expects WriteFigure to fail with `code`, a message containing every one of `words`, and no
// file in the (empty) output folder.
void ExpectFailure(const std::string& name, const FigureOptions& o,
                   const std::vector<PlotPanel>& panels, ErrorCode code,
                   const std::vector<std::string>& words) {
  auto dir = TempDir("bad_" + name);
  Status st = WriteFigure(dir / "fig", o, panels);
  ASSERT_FALSE(st) << name;
  EXPECT_EQ(st.error().code, code) << name << ": " << st.error().message;
  for (const std::string& w : words) {
    EXPECT_NE(st.error().message.find(w), std::string::npos) << name << ": " << st.error().message;
  }
  EXPECT_EQ(CountFiles(dir), 0u) << name << ": file left behind";
}

TEST(PlotTest, MismatchedSizesNameTheSeriesAndField) {
  PlotPanel base;
  base.series.push_back({.label = "ok", .x = {1, 2, 3}, .y = {1, 2, 3}});
  base.series.push_back({.label = "DEM run 7", .x = {1, 2, 3}, .y = {1, 2, 3}});
  auto with = [&](auto edit) {
    PlotPanel p = base;
    edit(p.series[1]);
    return std::vector{p};
  };
  const auto kBad = ErrorCode::kInvalidArgument;
  ExpectFailure("y", {}, with([](PlotSeries& s) { s.y = {1, 2}; }), kBad, {"DEM run 7", "y has 2"});
  ExpectFailure("ylo", {}, with([](PlotSeries& s) {
                  s.y_lo = {0, 1}, s.y_hi = {2, 3, 4};
                }),
                kBad, {"DEM run 7", "y_lo"});
  ExpectFailure("xhi", {}, with([](PlotSeries& s) {
                  s.x_lo = {0, 1, 2};
                }),
                kBad, {"DEM run 7", "x_lo is given without x_hi"});
  ExpectFailure("hollow", {}, with([](PlotSeries& s) { s.hollow = {true}; }), kBad,
                {"DEM run 7", "hollow"});
  ExpectFailure("colour", {}, with([](PlotSeries& s) { s.colour = 8; }), kBad,
                {"DEM run 7", "colour"});
}

TEST(PlotTest, LogAxisRejectsNonPositiveData) {
  PlotPanel p;
  p.title = "profiles";
  p.log_y = true;
  p.series.push_back({.label = "vx", .x = {1, 2, 3}, .y = {1, 0, 2}});
  ExpectFailure("logy", {}, {p}, ErrorCode::kInvalidArgument,
                {"profiles", "vx", "y[1] = 0", "log y axis"});
  p.log_y = false;
  p.log_x = true;
  p.series[0].y = {1, 2, 3};
  p.series[0].x_lo = {0.5, -1, 2};
  p.series[0].x_hi = {2, 3, 4};
  ExpectFailure("logx", {}, {p}, ErrorCode::kInvalidArgument, {"vx", "x_lo[1]", "log x axis"});
  p.series[0].x_lo.clear(), p.series[0].x_hi.clear();
  p.x_range = {{0.0, 10.0}};
  ExpectFailure("logrange", {}, {p}, ErrorCode::kInvalidArgument, {"x_range", "log"});
}

TEST(PlotTest, RejectsBadFigureShapeAndFormats) {
  PlotPanel p;
  p.series.push_back({.x = {1, 2}, .y = {3, 4}});
  const auto kBad = ErrorCode::kInvalidArgument;
  ExpectFailure("empty", {}, {}, kBad, {"no panels"});
  ExpectFailure("fit", {.rows = 1, .cols = 2}, {p, p, p}, kBad, {"3 panels", "1 x 2"});
  ExpectFailure("format", {.formats = {"png", "jpg"}}, {p}, kBad, {"\"jpg\""});
  ExpectFailure("twice", {.formats = {"png", "png"}}, {p}, kBad, {"twice"});
  ExpectFailure("size", {.width_px = 0}, {p}, kBad, {"width_px"});
  PlotPanel nan = p;
  nan.title = "empty one";
  nan.series[0].y = {NAN, INFINITY};
  ExpectFailure("nan", {.rows = 1, .cols = 2}, {p, nan}, ErrorCode::kData,
                {"panels[1] \"empty one\"", "no finite point"});
}

TEST(PlotTest, MissingFolderIsNamed) {
  auto dir = TempDir("folder");
  PlotPanel p;
  p.series.push_back({.x = {1, 2}, .y = {3, 4}});
  Status st = WriteFigure(dir / "missing" / "fig", {}, std::vector{p});
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().code, ErrorCode::kIo);
  EXPECT_NE(st.error().message.find((dir / "missing").string()), std::string::npos)
      << st.error().message;
  EXPECT_EQ(CountFiles(dir), 0u);
}

}  // namespace
}  // namespace splash::core
