#include "tracking/frame_source.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <fstream>

namespace splash::tracking {
namespace {

using core::ErrorCode;

bool IsImageFile(const std::filesystem::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e == ".png" || e == ".tif" || e == ".tiff" || e == ".bmp" || e == ".jpg" || e == ".jpeg" ||
         e == ".pgm";
}

// The indices of a sequence of n frames that input.first, last and stride select.
std::vector<int> SelectedIndices(int n, const FrameSourceOptions& o) {
  std::vector<int> out;
  for (int idx = o.first; idx < n && (o.last < 0 || idx <= o.last); idx += o.stride) {
    out.push_back(idx);
  }
  return out;
}

// kInvalidArgument, naming `where`, when input.first lies beyond a sequence of n frames.
core::Status CheckFirstWithin(int n, const std::string& where, const FrameSourceOptions& o) {
  if (o.first < n) return core::Ok();
  return core::Fail(ErrorCode::kInvalidArgument,
                    "{}: input.first = {} is beyond the last frame ({} frames, 0-{})", where,
                    o.first, n, n - 1);
}

class FileListSource : public FrameSource {
 public:
  FileListSource(std::vector<std::filesystem::path> files, const FrameSourceOptions& o) {
    options_ = o;
    indices_ = SelectedIndices(static_cast<int>(files.size()), o);
    for (const int idx : indices_) files_.push_back(files[idx]);
  }
  core::Result<bool> Next(cv::Mat* frame, int* frame_index) override {
    while (pos_ < files_.size()) {
      const auto& path = files_[pos_];
      *frame_index = indices_[pos_];
      ++pos_;
      cv::Mat raw;
      try {
        raw = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
      } catch (const cv::Exception&) {
        raw.release();
      }
      if (raw.empty()) {
        if (options_.skip_bad) {
          ++skipped_;
          continue;
        }
        return core::Fail(ErrorCode::kData, "{}: unreadable or truncated image (frame {})",
                          path.string(), *frame_index);
      }
      SPLASH_RETURN_IF_ERROR(Convert(raw, path.string(), frame));
      return true;
    }
    return false;
  }
  int size() const override { return static_cast<int>(files_.size()); }

 private:
  std::vector<std::filesystem::path> files_;
  std::vector<int> indices_;
  size_t pos_ = 0;
};

class VideoSource : public FrameSource {
 public:
  VideoSource(std::filesystem::path path, const FrameSourceOptions& o) : path_(std::move(path)) {
    options_ = o;
  }
  core::Status Init() {
    if (!cap_.open(path_.string())) {
      return core::Fail(ErrorCode::kInvalidArgument, "{}: cannot open as a video", path_.string());
    }
    declared_ = cap_.get(cv::CAP_PROP_FRAME_COUNT);
    return core::Ok();
  }
  core::Result<bool> Next(cv::Mat* frame, int* frame_index) override {
    cv::Mat raw;
    while (cap_.read(raw)) {
      const int idx = index_++;
      if (idx < options_.first || (idx - options_.first) % options_.stride != 0) continue;
      if (options_.last >= 0 && idx > options_.last) return false;
      *frame_index = idx;
      SPLASH_RETURN_IF_ERROR(Convert(raw, fmt::format("{} frame {}", path_.string(), idx), frame));
      return true;
    }
    // The container's header says how many frames it holds: fewer decoded is a truncated file.
    const int wanted = options_.last >= 0 ? options_.last + 1 : static_cast<int>(declared_);
    if (declared_ > 0 && index_ < std::min(wanted, static_cast<int>(declared_))) {
      return core::Fail(ErrorCode::kData,
                        "{}: the video ends after frame {} but its header declares {} frames: "
                        "truncated or corrupt file (give --last {} to track the readable part)",
                        path_.string(), index_ - 1, static_cast<long>(declared_),
                        std::max(0, index_ - 1));
    }
    SPLASH_RETURN_IF_ERROR(CheckFirstWithin(index_, path_.string(), options_));
    return false;
  }
  int size() const override { return -1; }

 private:
  std::filesystem::path path_;
  cv::VideoCapture cap_;
  int index_ = 0;
  double declared_ = 0;
};

class MultipageSource : public FrameSource {
 public:
  MultipageSource(std::vector<cv::Mat> pages, std::filesystem::path path,
                  const FrameSourceOptions& o)
      : pages_(std::move(pages)), path_(std::move(path)) {
    options_ = o;
  }
  core::Result<bool> Next(cv::Mat* frame, int* frame_index) override {
    while (pos_ < pages_.size()) {
      const int idx = static_cast<int>(pos_++);
      if (idx < options_.first || (idx - options_.first) % options_.stride != 0) continue;
      if (options_.last >= 0 && idx > options_.last) return false;
      *frame_index = idx;
      SPLASH_RETURN_IF_ERROR(
          Convert(pages_[idx], fmt::format("{} page {}", path_.string(), idx), frame));
      pages_[idx].release();
      return true;
    }
    return false;
  }
  int size() const override { return static_cast<int>(pages_.size()); }

 private:
  std::vector<cv::Mat> pages_;
  std::filesystem::path path_;
  size_t pos_ = 0;
};

// The IFD chain of a (Big)TIFF: number of directories and whether a link points outside the file.
struct TiffChain {
  int pages = 0;
  bool broken = false;
};

TiffChain WalkTiffDirectories(const std::filesystem::path& path) {
  TiffChain out;
  std::ifstream f(path, std::ios::binary);
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (!f || ec) return out;
  unsigned char h[16] = {};
  if (!f.read(reinterpret_cast<char*>(h), 8)) return out;
  const bool le = h[0] == 'I';
  auto get = [&](const unsigned char* p, int n) {
    uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= uint64_t(p[le ? i : n - 1 - i]) << (8 * i);
    return v;
  };
  const uint64_t magic = get(h + 2, 2);
  const bool big = magic == 43;
  if (magic != 42 && !big) return out;
  uint64_t offset = big ? 0 : get(h + 4, 4);
  if (big) {
    if (!f.read(reinterpret_cast<char*>(h + 8), 8)) return out;
    offset = get(h + 8, 8);
  }
  const int count_bytes = big ? 8 : 2, entry_bytes = big ? 20 : 12, link_bytes = big ? 8 : 4;
  while (offset != 0 && out.pages < 1000000) {
    unsigned char buf[8];
    if (offset + count_bytes > size || !f.seekg(static_cast<std::streamoff>(offset)) ||
        !f.read(reinterpret_cast<char*>(buf), count_bytes)) {
      out.broken = true;
      break;
    }
    const uint64_t entries = get(buf, count_bytes);
    const uint64_t link_at = offset + count_bytes + entries * entry_bytes;
    ++out.pages;
    if (link_at + link_bytes > size || !f.seekg(static_cast<std::streamoff>(link_at)) ||
        !f.read(reinterpret_cast<char*>(buf), link_bytes)) {
      out.broken = true;
      break;
    }
    const uint64_t next = get(buf, link_bytes);
    if (next != 0 && next >= size) {
      out.broken = true;
      break;
    }
    offset = next;
  }
  return out;
}

}  // namespace

bool NaturalLess(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) &&
        std::isdigit(static_cast<unsigned char>(b[j]))) {
      size_t i2 = i, j2 = j;
      while (i2 < a.size() && std::isdigit(static_cast<unsigned char>(a[i2]))) ++i2;
      while (j2 < b.size() && std::isdigit(static_cast<unsigned char>(b[j2]))) ++j2;
      std::string na = a.substr(i, i2 - i), nb = b.substr(j, j2 - j);
      na.erase(0, std::min(na.find_first_not_of('0'), na.size()));
      nb.erase(0, std::min(nb.find_first_not_of('0'), nb.size()));
      if (na.size() != nb.size()) return na.size() < nb.size();
      if (na != nb) return na < nb;
      i = i2;
      j = j2;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

core::Status FrameSourceOptions::Validate() const {
  if (first < 0) return core::Fail(ErrorCode::kInvalidArgument, "input.first must be >= 0");
  if (last >= 0 && last < first) {
    return core::Fail(ErrorCode::kInvalidArgument, "input.last must be >= input.first");
  }
  if (stride < 1) return core::Fail(ErrorCode::kInvalidArgument, "input.stride must be >= 1");
  if (channel < -1 || channel > 2) {
    return core::Fail(ErrorCode::kInvalidArgument, "input.channel must be -1, 0, 1 or 2");
  }
  return core::Ok();
}

core::Status FrameSource::Convert(const cv::Mat& raw, const std::string& where, cv::Mat* out) {
  cv::Mat grey;
  if (raw.channels() == 1) {
    grey = raw;
  } else if (options_.channel >= 0 && options_.channel < std::min(raw.channels(), 3)) {
    // Channels are counted in RGB(A) order, as trackpy, PIL and users count them; OpenCV
    // decodes colour images as BGR(A).
    cv::extractChannel(raw, grey, rgb_order_ ? options_.channel : 2 - options_.channel);
  } else if (rgb_order_) {
    cv::cvtColor(raw, grey, raw.channels() == 4 ? cv::COLOR_RGBA2GRAY : cv::COLOR_RGB2GRAY);
  } else {
    cv::cvtColor(raw, grey, raw.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  }
  double scale = 1.0;
  switch (grey.depth()) {
    case CV_8U:
      scale = 1.0 / 255;
      break;
    case CV_16U:
      scale = 1.0 / 65535;
      break;
    case CV_32F:
    case CV_64F:
      scale = 1.0;
      break;
    default:
      return core::Fail(ErrorCode::kData,
                        "{}: unsupported pixel type (use 8 or 16 bit integers or floats)", where);
  }
  if (full_scale_ == 0) full_scale_ = 1.0 / scale;
  grey.convertTo(*out, CV_32F, scale);
  if (options_.dark_particles) *out = 1.0 - *out;
  if (size_.area() == 0) {
    size_ = out->size();
  } else if (out->size() != size_) {
    return core::Fail(ErrorCode::kData, "{}: frame size {}x{} differs from the first frame's {}x{}",
                      where, out->cols, out->rows, size_.width, size_.height);
  }
  return core::Ok();
}

namespace {

// Frames already in memory (FrameInput::InMemory): read by index, converted one at a time.
class MemorySource : public FrameSource {
 public:
  MemorySource(const std::vector<cv::Mat>* frames, std::string name, const FrameSourceOptions& o)
      : frames_(frames), name_(std::move(name)) {
    options_ = o;
    rgb_order_ = true;
    indices_ = SelectedIndices(static_cast<int>(frames->size()), o);
  }
  core::Result<bool> Next(cv::Mat* frame, int* frame_index) override {
    if (pos_ >= indices_.size()) return false;
    *frame_index = indices_[pos_++];
    last_raw_ = &(*frames_)[*frame_index];
    SPLASH_RETURN_IF_ERROR(
        Convert(*last_raw_, fmt::format("{} frame {}", name_, *frame_index), frame));
    return true;
  }
  int size() const override { return static_cast<int>(indices_.size()); }
  const cv::Mat* last_raw() const override { return last_raw_; }

 private:
  const std::vector<cv::Mat>* frames_;
  std::string name_;
  std::vector<int> indices_;
  size_t pos_ = 0;
  const cv::Mat* last_raw_ = nullptr;
};

}  // namespace

core::Result<std::unique_ptr<FrameSource>> FrameInput::Open(const FrameSourceOptions& o) const {
  if (frames == nullptr) return FrameSource::Open(path, o);
  SPLASH_RETURN_IF_ERROR(o.Validate());
  if (frames->empty()) {
    return core::Fail(ErrorCode::kInvalidArgument, "{}: no frames", path.string());
  }
  SPLASH_RETURN_IF_ERROR(CheckFirstWithin(static_cast<int>(frames->size()), path.string(), o));
  return std::unique_ptr<FrameSource>(new MemorySource(frames, path.string(), o));
}

core::Result<std::unique_ptr<FrameSource>> FrameSource::Open(const std::filesystem::path& input,
                                                             const FrameSourceOptions& o) {
  SPLASH_RETURN_IF_ERROR(o.Validate());
  std::error_code ec;
  std::vector<std::filesystem::path> files;
  std::filesystem::path dir = input;
  std::string prefix;
  const std::string s = input.string();
  if (!s.empty() && s.back() == '*') {
    dir = input.parent_path();
    prefix = input.filename().string();
    prefix.pop_back();
  }
  if (std::filesystem::is_directory(dir, ec)) {
    for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
      if (!entry.is_regular_file()) continue;
      const std::string name = entry.path().filename().string();
      if (!prefix.empty() ? name.rfind(prefix, 0) == 0 : IsImageFile(entry.path())) {
        files.push_back(entry.path());
      }
    }
    if (files.empty()) {
      return core::Fail(ErrorCode::kInvalidArgument, "{}: no image files found", s);
    }
    std::sort(files.begin(), files.end(), [](const auto& a, const auto& b) {
      return NaturalLess(a.filename().string(), b.filename().string());
    });
    SPLASH_RETURN_IF_ERROR(CheckFirstWithin(static_cast<int>(files.size()), s, o));
    return std::unique_ptr<FrameSource>(new FileListSource(std::move(files), o));
  }
  if (!std::filesystem::is_regular_file(input, ec)) {
    return core::Fail(ErrorCode::kInvalidArgument, "{}: no such file or folder", s);
  }
  std::string ext = input.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (ext == ".tif" || ext == ".tiff") {
    std::vector<cv::Mat> pages;
    if (!cv::imreadmulti(s, pages, cv::IMREAD_UNCHANGED) || pages.empty()) {
      return core::Fail(ErrorCode::kData, "{}: unreadable TIFF", s);
    }
    // OpenCV stops quietly at a truncated page: the directory chain tells.
    const TiffChain chain = WalkTiffDirectories(input);
    if (chain.broken && (o.last < 0 || o.last >= static_cast<int>(pages.size()))) {
      return core::Fail(ErrorCode::kData,
                        "{}: truncated or corrupt TIFF: page {}'s directory points past the end "
                        "of the file ({} pages readable; give --last {} to track them)",
                        s, chain.pages - 1, pages.size(), pages.size() - 1);
    }
    if (o.first >= static_cast<int>(pages.size())) {
      return core::Fail(ErrorCode::kInvalidArgument,
                        "{}: input.first = {} is beyond the last page ({} pages, 0-{})", s, o.first,
                        pages.size(), pages.size() - 1);
    }
    return std::unique_ptr<FrameSource>(new MultipageSource(std::move(pages), input, o));
  }
  auto v = std::make_unique<VideoSource>(input, o);
  SPLASH_RETURN_IF_ERROR(v->Init());
  return std::unique_ptr<FrameSource>(std::move(v));
}

}  // namespace splash::tracking
