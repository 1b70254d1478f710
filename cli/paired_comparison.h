#pragma once
// Paired comparison of two selection strategies over the same seeds: is a difference of the means
// more than the seeds' scatter? interrap tune's verdict against static selection (docs/cli.md).

#include <cstddef>
#include <span>
#include <string_view>

namespace interrap::cli {

/// The mean of the per-seed differences a[i] - b[i] and its 95% interval (Student's t with n - 1
/// degrees of freedom). With fewer than two seeds the interval is unbounded unless the difference
/// is zero; with identical differences on every seed it is that one value.
struct PairedDifference {
  double mean = 0.0;
  double low = 0.0;
  double high = 0.0;
  std::size_t seeds = 0;

  /// True when the whole interval lies above zero.
  bool above_zero() const { return low > 0.0; }
  /// True when the whole interval lies below zero.
  bool below_zero() const { return high < 0.0; }
};

/// The paired difference of `a` and `b`, which must have the same length.
PairedDifference paired_difference(std::span<const double> a, std::span<const double> b);

/// How one strategy compares with another on held-out seeds, lexicographically: orders done, then
/// collisions (fewer is better), each only where its interval excludes zero.
enum class PairedVerdict { better, worse, no_difference, tie };

/// The verdict for `done` (more is better) and `collisions` (fewer is better): decided by the orders
/// done when their interval excludes zero; else by the collisions when theirs excludes zero and the
/// orders' mean does not point the other way; a tie when both are zero on every seed; else no
/// difference the seeds can tell.
PairedVerdict paired_verdict(const PairedDifference& done, const PairedDifference& collisions);

std::string_view to_string(PairedVerdict verdict);

}  // namespace interrap::cli
