#pragma once
// A message longer than one MQTT payload (MqttOptions::max_message_bytes, 64 KiB) travels as numbered
// fragments: consecutive publishes on the same topic, each with its own sequence number
// (interrap-seq) and the user property
//
//   interrap-fragment: K/N/FIRST      fragment K of N (1 <= K <= N, N >= 2); FIRST is the seq of fragment 1
//
// so a fragment's seq is FIRST + K - 1. The receiver keeps the fragments of each message until all N
// have come, joins them in order and reads the whole as one message. Everything here is untrusted: a
// header that does not parse or does not fit the fragments before it is malformed; a message whose
// fragments add up to more than the bound, or more buffered at once than the bound, is oversized; both
// are dropped with a reason, never a crash. No broker is needed: the fuzzer drives this directly.

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace interrap::cooperation {

/// The user property that carries a fragment's header.
inline constexpr const char* kFragmentProperty = "interrap-fragment";

struct FragmentHeader {
  std::uint32_t index = 0;  ///< K, from 1
  std::uint32_t count = 0;  ///< N, at least 2
  std::uint64_t first = 0;  ///< the seq of fragment 1
  friend bool operator==(const FragmentHeader&, const FragmentHeader&) = default;
};

/// "K/N/FIRST".
std::string to_string(const FragmentHeader& header);
/// Reads "K/N/FIRST"; nullopt with `error` set when it is not one (K or N out of range included).
std::optional<FragmentHeader> parse_fragment_header(std::string_view text, std::string& error);

/// Reassembles fragmented messages. Not thread-safe.
class FragmentAssembler {
 public:
  /// A whole message may be at most `max_message_bytes`; the fragments of unfinished messages may hold
  /// at most `max_buffered_bytes` together.
  FragmentAssembler(std::size_t max_message_bytes, std::size_t max_buffered_bytes)
      : max_message_(max_message_bytes), max_buffered_(max_buffered_bytes) {}

  enum class Result : std::uint8_t { incomplete, complete, malformed, oversized };
  /// Takes the fragment with sequence number `seq` of stream `stream` (one sender to one receiver in one
  /// epoch). On complete, `whole` is the joined message; on malformed or oversized, `error` says why and
  /// the message's fragments so far are dropped.
  Result add(const std::string& stream, std::uint64_t seq, const FragmentHeader& header,
             std::string_view payload, std::string& whole, std::string& error);

  /// Bytes held for unfinished messages.
  std::size_t buffered_bytes() const { return buffered_; }
  /// Unfinished messages.
  std::size_t partial() const { return partial_.size(); }

  /// Splits `text` into fragments of at most `fragment_bytes` (at least 2 of them when it is longer).
  static std::vector<std::string_view> split(std::string_view text, std::size_t fragment_bytes);

 private:
  struct Partial {
    std::uint32_t count = 0;
    std::size_t bytes = 0;
    std::map<std::uint32_t, std::string> fragments;  // by K
  };
  void drop(std::map<std::pair<std::string, std::uint64_t>, Partial>::iterator it);

  std::size_t max_message_;
  std::size_t max_buffered_;
  std::size_t buffered_ = 0;
  std::map<std::pair<std::string, std::uint64_t>, Partial> partial_;  // by (stream, first)
};

}  // namespace interrap::cooperation
