#include "kb/spelling.h"

#include <algorithm>
#include <vector>

namespace interrap::kb {

std::size_t edit_distance(std::string_view a, std::string_view b, std::size_t limit) {
  const std::size_t longer = std::max(a.size(), b.size()), shorter = std::min(a.size(), b.size());
  if (longer - shorter > limit) return limit + 1;
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i)
    d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j)
    d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      d[i][j] =
          std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return std::min(d[a.size()][b.size()], limit + 1);
}

void NearestName::consider(std::string_view name) {
  std::size_t d = edit_distance(word_, name, 2);
  if (prefixes_ == Prefixes::as_one_edit && word_.size() >= 3 && name.starts_with(word_))
    d = std::min<std::size_t>(d, 1);
  if (2 * d < word_.size() && d < best_distance_) {
    best_distance_ = d;
    best_ = std::string(name);
  }
}

std::string NearestName::did_you_mean() const {
  return best_.empty() ? std::string() : ": did you mean '" + best_ + "'?";
}

std::string did_you_mean(std::string_view word, std::span<const std::string_view> names) {
  if (names.size() > kMaxSuggestionNames || word.size() > kMaxSuggestedWordLength) return {};
  NearestName nearest(word);
  for (std::string_view name : names)
    nearest.consider(name);
  return nearest.did_you_mean();
}

}  // namespace interrap::kb
