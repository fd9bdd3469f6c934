#include "core/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <fstream>
#include <iterator>
#include <system_error>

namespace splash::core {
namespace {
std::atomic<unsigned> g_counter{0};
}  // namespace

AtomicOutput::AtomicOutput(std::filesystem::path final_path) : final_path_(std::move(final_path)) {
  const std::string name = fmt::format(".tmp-{}-{}-{}", static_cast<long>(::getpid()),
                                       g_counter.fetch_add(1), final_path_.filename().string());
  temp_path_ = final_path_.parent_path() / name;
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove(temp_path_, ec);
  }
}

Status AtomicOutput::Commit() {
  std::error_code ec;
  if (!std::filesystem::exists(temp_path_, ec)) {
    return Fail(ErrorCode::kIo, "{}: temporary file {} was not written", final_path_.string(),
                temp_path_.string());
  }
  std::filesystem::rename(temp_path_, final_path_, ec);
  if (ec) {
    return Fail(ErrorCode::kIo, "{}: cannot rename from {}: {}", final_path_.string(),
                temp_path_.string(), ec.message());
  }
  committed_ = true;
  return Ok();
}

Status WriteAtomically(const std::filesystem::path& final_path,
                       const std::function<Status(const std::filesystem::path&)>& writer) {
  AtomicOutput out(final_path);
  try {
    Status st = writer(out.temp_path());
    if (!st) {
      // Name the file the user asked for, not the temporary.
      Error e = st.error();
      const std::string tmp = out.temp_path().string();
      for (size_t pos; (pos = e.message.find(tmp)) != std::string::npos;) {
        e.message.replace(pos, tmp.size(), final_path.string());
      }
      return tl::unexpected(e);
    }
  } catch (const std::exception& e) {
    return Fail(ErrorCode::kIo, "{}: writing failed: {}", final_path.string(), e.what());
  }
  return out.Commit();
}

Status WriteTextAtomically(const std::filesystem::path& path, const std::string& text) {
  return WriteAtomically(path, [&](const std::filesystem::path& tmp) -> Status {
    std::ofstream f(tmp, std::ios::binary);
    if (!f) return Fail(ErrorCode::kIo, "{}: cannot open for writing", path.string());
    f << text;
    f.close();
    if (!f) return Fail(ErrorCode::kIo, "{}: write failed", path.string());
    return Ok();
  });
}

Result<std::string> ReadWholeFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Fail(ErrorCode::kIo, "{}: cannot open for reading", path.string());
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return Fail(ErrorCode::kIo, "{}: read error", path.string());
  return text;
}

}  // namespace splash::core
