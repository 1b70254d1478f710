#pragma once
// The toolkit's one 64-bit mixing function, for hashes and seeds that must be the same on every
// platform and in every run (planner state hashes, fault and sensor-noise seeds; traces depend on them).

#include <cstdint>

namespace interrap::kb {

/// The finaliser of SplitMix64 (Steele, Lea and Flood, "Fast splittable pseudorandom number
/// generators", OOPSLA 2014): a fast 64-bit mixing function with full avalanche.
constexpr std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

}  // namespace interrap::kb
