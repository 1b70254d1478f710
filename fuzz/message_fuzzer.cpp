// libFuzzer harness of the ACL message reader (cooperation/message.h), which reads every message an
// MqttTransport takes from the network (cooperation/mqtt/): the input is parsed as one message and as a
// trace of messages. A message that parses must print to text that parses back to the same message and
// prints the same.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "cooperation/message.h"
#include "fuzz/fuzz_check.h"

namespace {

using interrap::fuzz::check_diagnostics;
using interrap::fuzz::fail;
using namespace interrap::cooperation;
namespace kb = interrap::kb;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  kb::Diagnostics diagnostics;
  const auto message = parse_message(text, diagnostics);
  check_diagnostics(message.has_value(), diagnostics);
  if (message) {
    const std::string printed = to_string(*message);
    kb::Diagnostics again;
    const auto reread = parse_message(printed, again);
    if (!reread) fail("printed message does not parse back: " + printed, again);
    if (!(*reread == *message)) fail("round trip changed the message: " + printed, again);
    if (to_string(*reread) != printed) fail("round trip changed the text: " + printed, again);
  }
  kb::Diagnostics trace_diagnostics;
  const auto messages = parse_messages(text, trace_diagnostics);
  check_diagnostics(true, trace_diagnostics);
  for (const Message& m : messages)
    (void)to_string(m);
  return 0;
}
