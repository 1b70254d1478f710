// libFuzzer harness of the world/agent protocol reader (domains/remote/protocol.h), which reads every
// message a world process or an agent process takes from the broker: the input is parsed as one ACL
// message and its content decoded as a protocol term. A term that decodes must encode to a term that
// decodes to the same encoding.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "cooperation/message.h"
#include "domains/remote/protocol.h"
#include "fuzz/fuzz_check.h"
#include "kb/printer.h"

namespace {

using interrap::fuzz::check_diagnostics;
using interrap::fuzz::fail;
namespace kb = interrap::kb;
namespace remote = interrap::domains::remote;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  kb::Diagnostics diagnostics;
  const auto message = interrap::cooperation::parse_message(text, diagnostics);
  check_diagnostics(message.has_value(), diagnostics);
  if (!message) return 0;
  std::string error;
  const auto decoded = remote::from_term(message->content, error);
  if (!decoded) {
    if (error.empty()) fail("a term that does not decode gives no reason", diagnostics);
    return 0;
  }
  if (!error.empty()) fail("a term that decodes gives a reason: " + error, diagnostics);
  const kb::Term encoded = remote::to_term(*decoded);
  const auto again = remote::from_term(encoded, error);
  if (!again) fail("an encoded term does not decode: " + error + ": " + kb::to_string(encoded), diagnostics);
  if (!(remote::to_term(*again) == encoded))
    fail("round trip changed " + kb::to_string(encoded), diagnostics);
  return 0;
}
