#include "safeform/core/text_file.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <string_view>
#include <system_error>

#include "safeform/core/error.hpp"

namespace safeform {
namespace {

[[noreturn]] void fail(const std::filesystem::path& file, std::string_view what) {
  throw Error(std::string(file.string()).append(": ").append(what));
}

}  // namespace

std::string read_text_file(const std::filesystem::path& file) {
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(file, ec);
  if (ec || !std::filesystem::exists(status)) fail(file, "cannot read the file: it does not exist");
  if (std::filesystem::is_directory(status)) fail(file, "is a folder, not a file");
  if (!std::filesystem::is_regular_file(status)) fail(file, "is not a regular file");
  const std::uintmax_t bytes = std::filesystem::file_size(file, ec);
  if (ec) fail(file, "cannot read the file");
  if (bytes > kMaxInputFileBytes) {
    fail(file, "is " + std::to_string(bytes) + " bytes, more than the " +
                   std::to_string(kMaxInputFileBytes) + " an input file may have");
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(file, "cannot read the file");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void require_no_nul(std::string_view text, std::string_view source) {
  const std::size_t at = text.find('\0');
  if (at == std::string_view::npos) return;
  const auto line =
      1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n');
  throw Error(std::string(source)
                  .append(":")
                  .append(std::to_string(line))
                  .append(": a NUL byte (0x00): not a text file"));
}

}  // namespace safeform
