#include "core/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace splash::core {
namespace {
std::string FormatSeconds(double s) {
  if (!std::isfinite(s)) return "--:--";
  long t = std::lround(s);
  if (t >= 3600) return fmt::format("{}:{:02}:{:02}", t / 3600, (t / 60) % 60, t % 60);
  return fmt::format("{:02}:{:02}", t / 60, t % 60);
}
ProgressSink& Sink() {
  static ProgressSink sink;
  return sink;
}
}  // namespace

void SetProgressSink(ProgressSink sink) { Sink() = std::move(sink); }

ProgressReporter::ProgressReporter(uint64_t total, Options options)
    : total_(std::max<uint64_t>(total, 1)), options_(std::move(options)) {
  tty_ =
      options_.force_tty >= 0 ? options_.force_tty == 1 : ::isatty(::fileno(options_.stream)) == 1;
  start_ = last_draw_ = std::chrono::steady_clock::now();
  next_log_ = static_cast<uint64_t>(std::ceil(total_ * options_.log_every_percent / 100.0));
}

ProgressReporter::~ProgressReporter() { Finish(); }

void ProgressReporter::Add(uint64_t n) {
  uint64_t done = done_.fetch_add(n) + n;
  if (!options_.enabled) return;
  std::lock_guard<std::mutex> lock(mu_);
  if (finished_) return;
  auto now = std::chrono::steady_clock::now();
  if (tty_ || Sink()) {
    if (now - last_draw_ > std::chrono::milliseconds(100) || done >= total_) {
      last_draw_ = now;
      Print(done, false);
    }
  } else if (done < total_ &&
             (done >= next_log_ ||
              now - last_draw_ > std::chrono::duration<double>(options_.log_every_seconds))) {
    last_draw_ = now;
    Print(done, false);
    const uint64_t step =
        std::max<uint64_t>(1, static_cast<uint64_t>(total_ * options_.log_every_percent / 100.0));
    while (next_log_ <= done) next_log_ += step;
  }
}

void ProgressReporter::Finish() {
  std::lock_guard<std::mutex> lock(mu_);
  if (finished_) return;
  finished_ = true;
  if (options_.enabled) Print(done_.load(), true);
}

void ProgressReporter::Print(uint64_t done, bool final) {
  if (const ProgressSink& sink = Sink()) {
    sink(options_.label, std::min(done, total_), total_, final);
    return;
  }
  double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  double rate = elapsed > 0 ? done / elapsed : 0.0;
  double frac = std::min(1.0, static_cast<double>(done) / total_);
  double eta = rate > 0 ? (total_ - std::min(done, total_)) / rate : INFINITY;
  if (tty_) {
    const int width = 30;
    int filled = static_cast<int>(frac * width);
    std::string bar(filled, '#');
    bar.resize(width, ' ');
    fmt::print(options_.stream, "\r{} [{}] {:5.1f}% {:.3g}/s ETA {}{}", options_.label, bar,
               100 * frac, rate, FormatSeconds(eta), final ? "\n" : "");
  } else {
    fmt::print(options_.stream, "{}: {:.0f}% ({}/{}) {:.3g}/s elapsed {} ETA {}\n", options_.label,
               100 * frac, done, total_, rate, FormatSeconds(elapsed),
               final ? "00:00" : FormatSeconds(eta));
  }
  std::fflush(options_.stream);
}

}  // namespace splash::core
