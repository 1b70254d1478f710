#pragma once
// A trace sink with a size limit (docs/reliability.md, "Bounded resources"): a long run's BBC trace
// grows by one line per agent cycle (a 10,000 s KHEPERA run of crowded.yaml: about 260 MB), so
// `interrap run --trace` writes at most --max-trace-bytes. When the next record would not fit, the
// sink writes one notice line instead and nothing after it; the file, notice included, stays within
// the limit.

#include <cstdint>
#include <ostream>
#include <string>
#include <string_view>

#include "reactor/trace.h"

namespace interrap::domains {

/// The default of `interrap run --max-trace-bytes`: 1 GiB, about 70 simulated minutes of crowded.yaml's
/// twelve KHEPERA robots (4.6 million records), far more than any run one reads by eye.
inline constexpr std::uint64_t kDefaultMaxTraceBytes = std::uint64_t{1} << 30;
/// The smallest limit accepted: room for the notice line and a few records.
inline constexpr std::uint64_t kMinMaxTraceBytes = 1024;
/// Room kept for the notice line: it is shorter than this whatever the numbers in it.
inline constexpr std::uint64_t kTraceNoticeReserve = 256;

/// Writes records to a stream, one per line, until the next would take the file past `max_bytes`
/// (with kTraceNoticeReserve kept for the notice); then writes the notice and drops every later record.
class BoundedTraceSink final : public reactor::TraceSink {
 public:
  BoundedTraceSink(std::ostream& out, std::uint64_t max_bytes) : out_(out), max_bytes_(max_bytes) {}

  void write(std::string_view json_line) override {
    if (truncated_) {
      ++dropped_;
      return;
    }
    const std::uint64_t size = json_line.size() + 1;
    if (bytes_ + size + kTraceNoticeReserve > max_bytes_) {
      truncated_ = true;
      ++dropped_;
      const std::string n = notice(max_bytes_, records_);
      out_ << n << '\n';
      bytes_ += n.size() + 1;
      return;
    }
    out_ << json_line << '\n';
    bytes_ += size;
    ++records_;
  }

  /// The last line of a truncated trace.
  static std::string notice(std::uint64_t max_bytes, std::uint64_t records) {
    return "{\"truncated\":\"the trace reached --max-trace-bytes; later records are not written\","
           "\"max_trace_bytes\":" +
           std::to_string(max_bytes) + ",\"records\":" + std::to_string(records) + "}";
  }

  bool truncated() const { return truncated_; }
  std::uint64_t records() const { return records_; }  ///< records written
  std::uint64_t dropped() const { return dropped_; }  ///< records not written
  std::uint64_t bytes() const { return bytes_; }      ///< bytes written, the notice included

 private:
  std::ostream& out_;
  std::uint64_t max_bytes_;
  std::uint64_t bytes_ = 0;
  std::uint64_t records_ = 0;
  std::uint64_t dropped_ = 0;
  bool truncated_ = false;
};

}  // namespace interrap::domains
