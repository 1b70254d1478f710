#pragma once
// "Did you mean" for the toolkit's diagnostics (pattern files, scenarios, command-line options): the
// known name closest to a misspelt one, by one measure everywhere.

#include <cstddef>
#include <span>
#include <string>
#include <string_view>

namespace interrap::kb {

/// Edits (insert, delete, replace, swap two neighbours) that turn `a` into `b`; more than `limit` counts
/// as limit + 1, and words whose lengths differ by more than `limit` cost no table.
std::size_t edit_distance(std::string_view a, std::string_view b, std::size_t limit);

/// The closest to a misspelt word of the names shown to it: at most two edits and fewer than one per two
/// letters (so 'do' does not suggest 'ex', nor 'ab' anything); of equally close names the first shown.
/// The cost is quadratic in the lengths of the word and a name: callers bound both.
class NearestName {
 public:
  /// How a name that begins with the word (of three letters or more) counts.
  enum class Prefixes : bool { by_edits, as_one_edit };

  /// `word` must outlive this object.
  explicit NearestName(std::string_view word, Prefixes prefixes = Prefixes::by_edits)
      : word_(word), prefixes_(prefixes) {}

  void consider(std::string_view name);
  /// The closest name so far, or empty when none is close.
  const std::string& best() const { return best_; }
  /// ": did you mean 'x'?" for best(), or empty.
  std::string did_you_mean() const;

 private:
  std::string_view word_;
  Prefixes prefixes_;
  std::string best_;
  std::size_t best_distance_ = 3;
};

/// kMaxSuggestedWordLength: did_you_mean suggests nothing for a longer word. Twice the longest
/// identifier a scenario allows (64), so that a typo of one is still caught; the bound keeps one
/// suggestion cheap on hostile input.
inline constexpr std::size_t kMaxSuggestedWordLength = 128;
/// kMaxSuggestionNames: did_you_mean looks among at most this many names, else suggests nothing; a
/// longer list is not typed by hand.
inline constexpr std::size_t kMaxSuggestionNames = 1000;

/// ": did you mean 'x'?" for the name of `names` closest to `word`, or empty (also when the word or
/// the list is longer than the bounds above).
std::string did_you_mean(std::string_view word, std::span<const std::string_view> names);

}  // namespace interrap::kb
