#pragma once
/// @file
/// Reading the input files (scenarios, behavior trees) whole, within a size limit.

#include <cstdint>
#include <filesystem>
#include <string>

namespace safeform {

/// The largest input file safeform reads [bytes].
inline constexpr std::uintmax_t kMaxInputFileBytes = std::uintmax_t{10} * 1024 * 1024;

/// The whole of `file`, which must be a regular file of at most kMaxInputFileBytes.
/// @throws safeform::Error naming the file: missing, a folder, too large, or unreadable.
[[nodiscard]] std::string read_text_file(const std::filesystem::path& file);

}  // namespace safeform
