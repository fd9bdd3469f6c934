#include "core/logging.h"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

namespace splash::core {

void InitLogging(Verbosity verbosity) {
  spdlog::drop("splash");
  auto logger = spdlog::stderr_color_mt("splash");
  logger->set_pattern("[%H:%M:%S] [%^%l%$] %v");
  switch (verbosity) {
    case Verbosity::kQuiet:
      logger->set_level(spdlog::level::warn);
      break;
    case Verbosity::kNormal:
      logger->set_level(spdlog::level::info);
      break;
    case Verbosity::kVerbose:
      logger->set_level(spdlog::level::debug);
      break;
  }
  spdlog::set_default_logger(logger);
}

}  // namespace splash::core
