// libFuzzer harness of the world/agent protocol reader (domains/remote/protocol.h), which reads every
// message a world process or an agent process takes from the broker: the input is parsed as one ACL
// message and its content decoded as a protocol term. A term that decodes must encode to a term that
// decodes to the same encoding.
//
// An input that begins with "#fragments\n" is a series of fragments instead (cooperation/mqtt/
// fragments.h), one a line: `STREAM SEQ K/N/FIRST PAYLOAD`; they go through the FragmentAssembler as
// an MqttTransport takes them from the network, and each message they complete is read as above. The
// assembler must keep its bounds and say why it refused a fragment.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "cooperation/message.h"
#include "cooperation/mqtt/fragments.h"
#include "domains/remote/protocol.h"
#include "fuzz/fuzz_check.h"
#include "kb/printer.h"

namespace {

using interrap::fuzz::check_diagnostics;
using interrap::fuzz::fail;
namespace kb = interrap::kb;
namespace remote = interrap::domains::remote;
namespace cooperation = interrap::cooperation;

// Small bounds, so that the fuzzer reaches them.
constexpr std::size_t kMaxMessage = 4096;
constexpr std::size_t kMaxBuffered = 6000;

void read_message(std::string_view text) {
  kb::Diagnostics diagnostics;
  const auto message = cooperation::parse_message(text, diagnostics);
  check_diagnostics(message.has_value(), diagnostics);
  if (!message) return;
  std::string error;
  const auto decoded = remote::from_term(message->content, error);
  if (!decoded) {
    if (error.empty()) fail("a term that does not decode gives no reason", diagnostics);
    return;
  }
  if (!error.empty()) fail("a term that decodes gives a reason: " + error, diagnostics);
  const kb::Term encoded = remote::to_term(*decoded);
  const auto again = remote::from_term(encoded, error);
  if (!again) fail("an encoded term does not decode: " + error + ": " + kb::to_string(encoded), diagnostics);
  if (!(remote::to_term(*again) == encoded))
    fail("round trip changed " + kb::to_string(encoded), diagnostics);
}

// The next space-separated word of `line`.
std::string_view word(std::string_view& line) {
  const std::size_t space = line.find(' ');
  const std::string_view w = line.substr(0, space);
  line.remove_prefix(space == std::string_view::npos ? line.size() : space + 1);
  return w;
}

void read_fragments(std::string_view text) {
  cooperation::FragmentAssembler assembler(kMaxMessage, kMaxBuffered);
  const kb::Diagnostics none;
  while (!text.empty()) {
    const std::size_t end = text.find('\n');
    std::string_view line = text.substr(0, end);
    text.remove_prefix(end == std::string_view::npos ? text.size() : end + 1);
    const std::string stream(word(line));
    const std::string_view seq_text = word(line);
    std::uint64_t seq = 0;
    for (char c : seq_text.substr(0, 19))
      seq = seq * 10 + static_cast<std::uint64_t>(c >= '0' && c <= '9' ? c - '0' : 0);
    std::string error;
    const auto header = cooperation::parse_fragment_header(word(line), error);
    if (!header) {
      if (error.empty()) fail("a fragment header refused without a reason", none);
      continue;
    }
    std::string whole;
    error.clear();
    const auto result = assembler.add(stream, seq, *header, line, whole, error);
    if (assembler.buffered_bytes() > kMaxBuffered) fail("the assembler holds more than its bound", none);
    using Result = cooperation::FragmentAssembler::Result;
    if ((result == Result::malformed || result == Result::oversized) && error.empty())
      fail("a fragment refused without a reason", none);
    if (result != Result::complete) continue;
    if (whole.size() > kMaxMessage) fail("a joined message over the bound", none);
    read_message(whole);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  constexpr std::string_view kFragments = "#fragments\n";
  if (text.starts_with(kFragments)) {
    text.remove_prefix(kFragments.size());
    read_fragments(text);
  } else {
    read_message(text);
  }
  return 0;
}
