#pragma once
// Checks of numeric options that say what they want. CLI11's PositiveNumber and NonNegativeNumber
// report a bad value as "Value -1 not in range 0.000000 to 1797...(300 digits)...", the range of a
// double, whatever the option's type; these name the kind of number and repeat what was given.

#include <CLI/CLI.hpp>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

namespace interrap::cli {

/// A whole number from `least` to `most`, written in decimal digits only.
inline CLI::Validator whole_number_in(std::uint64_t least, std::uint64_t most) {
  const bool unbounded = most == std::numeric_limits<std::uint64_t>::max();
  return CLI::Validator(
      [least, most](std::string& text) -> std::string {
        std::uint64_t value = 0;
        const char* end = text.data() + text.size();
        const auto [stop, error] = std::from_chars(text.data(), end, value);
        if (text.empty() || error != std::errc() || stop != end || value < least || value > most) {
          return "expected a whole number from " + std::to_string(least) + " to " + std::to_string(most) +
                 ", got '" + text + "'";
        }
        return {};
      },
      unbounded ? (least == 0 ? std::string() : ">=" + std::to_string(least))
                : std::to_string(least) + ".." + std::to_string(most));
}

/// A whole number from `least` to the largest 64-bit one, written in decimal digits only.
inline CLI::Validator whole_number_at_least(std::uint64_t least) {
  return whole_number_in(least, std::numeric_limits<std::uint64_t>::max());
}

/// A finite number greater than zero (a duration in seconds, for instance).
inline CLI::Validator number_above_zero() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        double value = 0.0;
        const char* end = text.data() + text.size();
        const auto [stop, error] = std::from_chars(text.data(), end, value);
        if (text.empty() || error != std::errc() || stop != end || !std::isfinite(value) || value <= 0.0)
          return "expected a number greater than 0, got '" + text + "'";
        return {};
      },
      ">0");
}

}  // namespace interrap::cli
