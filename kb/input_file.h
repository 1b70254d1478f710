#pragma once
// The one reader of the files a user hands the toolkit (pattern files, HDDL domains and problems, plans,
// binding tables, scenarios, parameter files): whole, but never more than a limit, so a huge or endless
// input (a multi-gigabyte file, /dev/zero, a pipe that never closes its end... once the limit is read)
// is an error with the file's name instead of a hang or an exhausted memory.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "kb/diagnostic.h"

namespace interrap::kb {

/// kMaxInputFileBytes: 16 MiB. The largest input of the shipped data is an 81 KB HDDL problem and the
/// largest IPC 2020 total-order problems are a few MiB; 16 MiB is far above any real input and an
/// endless input is refused after a tenth of a second.
inline constexpr std::size_t kMaxInputFileBytes = std::size_t{16} << 20;

/// The text of the file at `path`, read to its end but never past `limit` bytes. Nothing, with one
/// error naming the file, when it cannot be opened or read, is a directory, or holds more than `limit`
/// bytes ("the file is larger than N bytes, the most `what` may have", at 1:1).
std::optional<std::string> read_input_file(const std::string& path, Diagnostics& diagnostics,
                                           std::size_t limit = kMaxInputFileBytes,
                                           std::string_view what = "an input file");

}  // namespace interrap::kb
