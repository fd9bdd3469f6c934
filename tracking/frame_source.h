// FrameSource: reads an image sequence frame by frame (streaming: one frame in memory at a time,
// except a multipage TIFF, which OpenCV 4.6 decodes whole):
// a folder of PNG/TIFF files in natural sort order, a glob-like prefix pattern, a multipage TIFF
// or a video file OpenCV reads. Frames come back as CV_32F grey in [0, 1] of full scale (8- or
// 16-bit input), inverted with `dark_particles`; colour frames are converted to grey or to one
// channel. Errors name the file (and frame). Not thread-safe.
#pragma once

#include <opencv2/core.hpp>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/error.h"

namespace splash::tracking {

struct FrameSourceOptions {
  int first = 0;  // first frame index to read
  int last = -1;  // last frame (inclusive); -1: to the end
  int stride = 1;
  bool dark_particles = false;  // dark grains on a bright background: invert
  int channel = -1;             // -1: convert colour to grey; 0, 1, 2: use that channel (R, G, B)
  bool skip_bad = false;        // skip unreadable frames (counted) instead of failing
  core::Status Validate() const;
};

class FrameSource {
 public:
  // `input`: a folder, a file (multipage TIFF or video), or a pattern "dir/prefix*" (files whose
  // names start with prefix). kInvalidArgument (exit 2) for an empty folder or a missing input.
  static core::Result<std::unique_ptr<FrameSource>> Open(const std::filesystem::path& input,
                                                         const FrameSourceOptions& options);
  virtual ~FrameSource() = default;

  // Reads the next frame; false at the end. `frame_index` receives the frame's index in the
  // sequence. Errors: unreadable or truncated image (names the file), size change (names the
  // frame and both sizes).
  virtual core::Result<bool> Next(cv::Mat* frame, int* frame_index) = 0;
  virtual int size() const = 0;  // frames to be read (after range and stride), -1 if unknown
  int skipped() const { return skipped_; }
  // The raw value of full scale (255 for 8-bit input, 65535 for 16-bit, 1 for float) of the
  // frames read so far; 0 before the first frame. Frames are divided by it: multiplying a
  // measured intensity by it gives the camera's counts (trackpy's units).
  double full_scale() const { return full_scale_; }
  // The caller's own image behind the last frame Next() returned, where the source reads from
  // memory (FrameInput::InMemory); nullptr for files. (Lets a test see that it is not a copy.)
  virtual const cv::Mat* last_raw() const { return nullptr; }

 protected:
  core::Status Convert(const cv::Mat& raw, const std::string& where, cv::Mat* out);
  FrameSourceOptions options_;
  int skipped_ = 0;
  double full_scale_ = 0;
  cv::Size size_{0, 0};
  bool rgb_order_ = false;  // colour channels in RGB(A) order (arrays), not OpenCV's BGR(A)
};

// What a sequence is read from: a path (folder, file or pattern, as FrameSource::Open takes), or
// frames already in memory (the Python module's arrays: cv::Mat headers over the caller's
// buffers, never copied here; each frame is converted to CV_32F when read, as a decoded file
// is; colour frames are in RGB(A) order, as numpy arrays from PIL or imageio hold them). The
// frames must stay alive and unchanged while a source reads them. Converts implicitly from a
// path, so that code taking a FrameInput takes a path as before.
struct FrameInput {
  FrameInput(std::filesystem::path p) : path(std::move(p)) {}  // NOLINT: implicit on purpose
  FrameInput(const std::string& p) : path(p) {}                // NOLINT
  FrameInput(const char* p) : path(p) {}                       // NOLINT
  // `name` names the frames in messages ("<array>").
  static FrameInput InMemory(const std::vector<cv::Mat>* frames, std::string name) {
    FrameInput in(std::filesystem::path(std::move(name)));
    in.frames = frames;
    return in;
  }
  std::string string() const { return path.string(); }
  core::Result<std::unique_ptr<FrameSource>> Open(const FrameSourceOptions& options) const;

  std::filesystem::path path;                    // in memory: the name
  const std::vector<cv::Mat>* frames = nullptr;  // non-null: in memory
};

// Natural ("human") ordering of file names: frame2 < frame10.
bool NaturalLess(const std::string& a, const std::string& b);

}  // namespace splash::tracking
