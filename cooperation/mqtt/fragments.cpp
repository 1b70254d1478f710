#include "cooperation/mqtt/fragments.h"

#include <charconv>
#include <limits>

namespace interrap::cooperation {
namespace {

// One unsigned decimal number of `text` up to `stop` (or the end), advancing `text` past it.
bool take_number(std::string_view& text, char stop, std::uint64_t& value) {
  const std::size_t end = stop == '\0' ? text.size() : text.find(stop);
  if (end == std::string_view::npos || end == 0 || end > 20) return false;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + end, value);
  if (ec != std::errc() || ptr != text.data() + end) return false;
  text.remove_prefix(stop == '\0' ? end : end + 1);
  return true;
}

// Unfinished messages at once: a sender's fragments come in order, so a handful per sender is plenty.
constexpr std::size_t kMaxPartial = 1024;

}  // namespace

std::string to_string(const FragmentHeader& header) {
  return std::to_string(header.index) + "/" + std::to_string(header.count) + "/" +
         std::to_string(header.first);
}

std::optional<FragmentHeader> parse_fragment_header(std::string_view text, std::string& error) {
  std::uint64_t k = 0, n = 0, first = 0;
  std::string_view rest = text;
  if (!take_number(rest, '/', k) || !take_number(rest, '/', n) || !take_number(rest, '\0', first)) {
    error = "fragment header '" + std::string(text.substr(0, 40)) + "' is not K/N/FIRST";
    return std::nullopt;
  }
  constexpr std::uint64_t kMax = std::numeric_limits<std::uint32_t>::max();
  if (n < 2 || n > kMax || k < 1 || k > n || first < 1 ||
      first > std::numeric_limits<std::uint64_t>::max() - n) {
    error = "fragment header '" + std::string(text) + "': need 1 <= K <= N, N >= 2, FIRST >= 1";
    return std::nullopt;
  }
  return FragmentHeader{static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(n), first};
}

std::vector<std::string_view> FragmentAssembler::split(std::string_view text, std::size_t fragment_bytes) {
  std::vector<std::string_view> out;
  if (fragment_bytes == 0) return out;
  for (std::size_t at = 0; at < text.size(); at += fragment_bytes)
    out.push_back(text.substr(at, fragment_bytes));
  return out;
}

void FragmentAssembler::drop(std::map<std::pair<std::string, std::uint64_t>, Partial>::iterator it) {
  buffered_ -= it->second.bytes;
  partial_.erase(it);
}

FragmentAssembler::Result FragmentAssembler::add(const std::string& stream, std::uint64_t seq,
                                                 const FragmentHeader& header, std::string_view payload,
                                                 std::string& whole, std::string& error) {
  const std::string where = "fragment " + std::to_string(header.index) + "/" + std::to_string(header.count);
  auto it = partial_.find({stream, header.first});
  if (seq != header.first + header.index - 1) {
    error = where + " has seq " + std::to_string(seq) +
            ", not FIRST + K - 1 = " + std::to_string(header.first + header.index - 1);
    if (it != partial_.end()) drop(it);
    return Result::malformed;
  }
  // An empty fragment would let unfinished messages pile up without holding any byte.
  if (payload.empty()) {
    error = where + " is empty";
    if (it != partial_.end()) drop(it);
    return Result::malformed;
  }
  if (it == partial_.end()) {
    if (partial_.size() >= kMaxPartial) {
      error = where + ": more than " + std::to_string(kMaxPartial) + " unfinished messages";
      return Result::oversized;
    }
    it = partial_.try_emplace({stream, header.first}).first;
    it->second.count = header.count;
  }
  Partial& p = it->second;
  if (p.count != header.count) {
    error = where + " of a message of " + std::to_string(p.count) + " fragments";
    drop(it);
    return Result::malformed;
  }
  if (p.fragments.contains(header.index)) return Result::incomplete;  // a second copy: the first counts
  if (p.bytes + payload.size() > max_message_) {
    error = where + ": the message grows past " + std::to_string(max_message_) + " bytes";
    drop(it);
    return Result::oversized;
  }
  if (buffered_ + payload.size() > max_buffered_) {
    error = where + ": unfinished messages would hold more than " + std::to_string(max_buffered_) + " bytes";
    drop(it);
    return Result::oversized;
  }
  p.fragments.emplace(header.index, std::string(payload));
  p.bytes += payload.size();
  buffered_ += payload.size();
  if (p.fragments.size() < p.count) return Result::incomplete;
  whole.clear();
  whole.reserve(p.bytes);
  for (const auto& [k, text] : p.fragments)
    whole += text;
  drop(it);
  return Result::complete;
}

}  // namespace interrap::cooperation
