#include "staged_folder.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <system_error>

#include "safeform/core/error.hpp"

namespace safeform::app {

StagedFolder::StagedFolder(std::filesystem::path folder) : folder_(std::move(folder)) {
  if (folder_.filename().empty()) folder_ = folder_.parent_path();  // "out/run/" names "out/run"
  const std::filesystem::path parent = folder_.parent_path().empty() ? "." : folder_.parent_path();
  std::error_code ec;
  std::filesystem::create_directories(folder_, ec);
  if (ec) {
    throw Error(
        fmt::format("{}: cannot create the output folder: {}", folder_.string(), ec.message()));
  }
  const std::string name = folder_.filename().string();
  const std::filesystem::path lock = parent / ("." + name + ".lock");
  lock_fd_ = ::open(lock.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
  if (lock_fd_ < 0) {
    throw Error(
        fmt::format("{}: cannot create the lock file: {}", lock.string(), std::strerror(errno)));
  }
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(lock_fd_);
    throw Error(
        fmt::format("{}: another safeform run is writing this folder (it holds {}); wait "
                    "for it to finish or give another --out",
                    folder_.string(), lock.string()));
  }
  // Held: whatever a killed run left staged is stale.
  staging_ = parent / (name + ".partial");
  std::filesystem::remove_all(staging_, ec);
  std::filesystem::create_directories(staging_, ec);
  if (ec) {
    ::close(lock_fd_);
    throw Error(
        fmt::format("{}: cannot create the staging folder: {}", staging_.string(), ec.message()));
  }
}

StagedFolder::~StagedFolder() {
  std::error_code ec;
  std::filesystem::remove_all(staging_, ec);  // nothing is left of a failed run
  ::close(lock_fd_);
}

void StagedFolder::write(const std::string& file_name, const std::string& text) {
  const std::filesystem::path path = staging_ / file_name;
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw Error(fmt::format("{}: cannot write {}", folder_.string(), file_name));
  staged_.push_back(file_name);
}

void StagedFolder::commit() {
  for (const std::string& file : staged_) {
    std::error_code ec;
    std::filesystem::rename(staging_ / file, folder_ / file, ec);
    if (ec) {
      throw Error(
          fmt::format("{}: cannot move {} into place: {}", folder_.string(), file, ec.message()));
    }
  }
}

}  // namespace safeform::app
