#pragma once
/// @file
/// Reading the input files (scenarios, behavior trees) whole, within a size limit.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace safeform {

/// The largest input file safeform reads [bytes].
inline constexpr std::uintmax_t kMaxInputFileBytes = std::uintmax_t{10} * 1024 * 1024;

/// The whole of `file`, which must be a regular file of at most kMaxInputFileBytes.
/// @throws safeform::Error naming the file: missing, a folder, too large, or unreadable.
[[nodiscard]] std::string read_text_file(const std::filesystem::path& file);

/// Checks that `text` holds no NUL byte, which no text format allows and parsers misreport.
/// @throws safeform::Error "SOURCE:LINE: a NUL byte (0x00): not a text file" at the first one.
void require_no_nul(std::string_view text, std::string_view source);

}  // namespace safeform
