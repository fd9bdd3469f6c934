// ProgressReporter: a progress bar with rate and ETA on a terminal, periodic log lines otherwise.
//
// On a TTY it redraws one line with '\r' at most ~10 times a second. When the stream is not a
// TTY (CI, Slurm, pipes) it never prints '\r': it writes one full line each time another
// `log_every_percent` of the work is done or `log_every_seconds` passed, and one at Finish().
// Thread-safe: Add() may be called from several threads.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <mutex>
#include <string>

namespace splash::core {

// Where progress goes instead of the stream, process-wide, while set (the Python module's
// callback or progress bar): called with the reporter's label, the units done and the total, at
// most ~10 times a second and once with `final` at Finish(), under the reporter's lock (from
// whichever thread called Add()). Reporters that are not enabled call nothing. An empty sink
// restores printing. Set it only while no reporter runs.
using ProgressSink =
    std::function<void(const std::string& label, uint64_t done, uint64_t total, bool final)>;
void SetProgressSink(ProgressSink sink);

class ProgressReporter {
 public:
  struct Options {
    std::string label = "progress";
    std::FILE* stream = stderr;
    double log_every_percent = 5.0;
    double log_every_seconds = 30.0;  // not a TTY: also a line when this long passed since the last
    bool enabled = true;              // false: print nothing (--quiet)
    int force_tty = -1;               // -1 detect with isatty(), 0 never, 1 always
  };
  ProgressReporter(uint64_t total, Options options);
  ~ProgressReporter();
  ProgressReporter(const ProgressReporter&) = delete;
  ProgressReporter& operator=(const ProgressReporter&) = delete;

  void Add(uint64_t n = 1);  // n more units done
  void Finish();             // final line; idempotent (the destructor calls it)
  bool is_tty() const { return tty_; }

 private:
  void Print(uint64_t done, bool final);
  uint64_t total_;
  Options options_;
  bool tty_ = false;
  std::atomic<uint64_t> done_{0};
  std::mutex mu_;
  uint64_t next_log_ = 0;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
};

}  // namespace splash::core
