#pragma once
/// @file
/// An output folder written all at once: files are staged beside it and moved into it only when
/// every one is written, and one run at a time may write it.

#include <filesystem>
#include <string>
#include <vector>

namespace safeform::app {

/// Stages a run's files in `<folder>.partial` beside `folder`, holding the lock file
/// `.<folder name>.lock` beside it, and moves them into `folder` on commit(). Destroyed without a
/// commit (a failed run), it removes what it staged and leaves `folder` as it was.
class StagedFolder {
 public:
  /// Claims the folder.
  /// @throws safeform::Error when another run holds it, or it cannot be created.
  explicit StagedFolder(std::filesystem::path folder);
  StagedFolder(const StagedFolder&) = delete;
  StagedFolder& operator=(const StagedFolder&) = delete;
  ~StagedFolder();

  /// Writes one file of the run into the staging folder.
  /// @throws safeform::Error if it cannot be written.
  void write(const std::string& file_name, const std::string& text);
  /// Moves every staged file into the folder, each by one rename (replacing a file of the same
  /// name), in the order written, and releases the folder.
  /// @throws safeform::Error if a file cannot be moved.
  void commit();
  /// The folder the files end up in.
  [[nodiscard]] const std::filesystem::path& folder() const { return folder_; }

 private:
  std::filesystem::path folder_;
  std::filesystem::path staging_;
  std::vector<std::string> staged_;
  int lock_fd_ = -1;
};

}  // namespace safeform::app
