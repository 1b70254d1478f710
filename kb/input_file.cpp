#include "kb/input_file.h"

#include <array>
#include <filesystem>
#include <fstream>

namespace interrap::kb {

std::optional<std::string> read_input_file(const std::string& path, Diagnostics& diagnostics,
                                           std::size_t limit, std::string_view what) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    diagnostics.error(path, {}, "cannot read the file");
    return std::nullopt;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    diagnostics.error(path, {}, "cannot read the file");
    return std::nullopt;
  }
  // Chunks until the end or one byte past the limit: an endless input stops here.
  std::string text;
  std::array<char, 65536> chunk;
  while (text.size() <= limit && in.read(chunk.data(), chunk.size()).gcount() > 0)
    text.append(chunk.data(), static_cast<std::size_t>(in.gcount()));
  if (in.bad()) {
    diagnostics.error(path, {}, "cannot read the file");
    return std::nullopt;
  }
  if (text.size() > limit) {
    diagnostics.error(path, {1, 1},
                      "the file is larger than " + std::to_string(limit) + " bytes, the most " +
                          std::string(what) + " may have");
    return std::nullopt;
  }
  return text;
}

}  // namespace interrap::kb
