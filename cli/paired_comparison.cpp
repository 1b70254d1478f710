#include "cli/paired_comparison.h"

#include <array>
#include <cassert>
#include <cmath>
#include <limits>

namespace interrap::cli {
namespace {

// Student's t, two-sided 95% (the 0.975 quantile), for 1 to 30 degrees of freedom; above 30 the
// table steps to 40, 60, 120 and the normal 1.96, each used from its own degrees of freedom on, so
// the interval is never narrower than the exact one.
constexpr std::array<double, 30> kStudentT975{
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
    2.120,  2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};

double student_t975(std::size_t degrees) {
  if (degrees <= kStudentT975.size()) return kStudentT975[degrees - 1];
  if (degrees < 40) return kStudentT975.back();
  if (degrees < 60) return 2.021;
  if (degrees < 120) return 2.000;
  return 1.980;
}

}  // namespace

PairedDifference paired_difference(std::span<const double> a, std::span<const double> b) {
  assert(a.size() == b.size());
  PairedDifference d;
  d.seeds = a.size();
  if (d.seeds == 0) return d;
  double sum = 0.0;
  for (std::size_t i = 0; i < d.seeds; ++i)
    sum += a[i] - b[i];
  const double n = static_cast<double>(d.seeds);
  d.mean = sum / n;
  double squares = 0.0;
  for (std::size_t i = 0; i < d.seeds; ++i) {
    const double e = a[i] - b[i] - d.mean;
    squares += e * e;
  }
  if (squares == 0.0) {
    // The same difference on every seed (one seed with no difference included): that value.
    if (d.seeds >= 2 || d.mean == 0.0) {
      d.low = d.high = d.mean;
      return d;
    }
  }
  if (d.seeds < 2) {
    d.low = -std::numeric_limits<double>::infinity();
    d.high = std::numeric_limits<double>::infinity();
    return d;
  }
  const double half = student_t975(d.seeds - 1) * std::sqrt(squares / (n - 1.0) / n);
  d.low = d.mean - half;
  d.high = d.mean + half;
  return d;
}

PairedVerdict paired_verdict(const PairedDifference& done, const PairedDifference& collisions) {
  if (done.above_zero()) return PairedVerdict::better;
  if (done.below_zero()) return PairedVerdict::worse;
  if (collisions.below_zero() && done.mean >= 0.0) return PairedVerdict::better;
  if (collisions.above_zero() && done.mean <= 0.0) return PairedVerdict::worse;
  const auto zero = [](const PairedDifference& d) { return d.low == 0.0 && d.high == 0.0; };
  return zero(done) && zero(collisions) ? PairedVerdict::tie : PairedVerdict::no_difference;
}

std::string_view to_string(PairedVerdict verdict) {
  switch (verdict) {
    case PairedVerdict::better:
      return "beats";
    case PairedVerdict::worse:
      return "is worse than";
    case PairedVerdict::no_difference:
      return "does not differ significantly from";
    case PairedVerdict::tie:
      return "ties with";
  }
  return {};
}

}  // namespace interrap::cli
