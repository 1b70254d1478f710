#pragma once
// The YAML tree of a scenario file (private to domains/): yaml-cpp's events built into nodes that keep
// their source positions, for the scenario reader of domains/scenario.cpp.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "kb/diagnostic.h"

namespace interrap::domains {

// A node of the document as the scenario reader needs it: every node keeps its position. Aliases and
// nodes after an error are `invalid`: their error is reported already, so readers skip them silently.
struct YamlNode {
  enum class Kind : std::uint8_t { null, scalar, list, mapping, invalid };
  Kind kind = Kind::null;
  kb::SourcePosition position;
  std::string text;             ///< a scalar's value
  std::vector<YamlNode> items;  ///< a list's items; a mapping's keys and values, alternating

  std::size_t size() const { return kind == Kind::mapping ? items.size() / 2 : items.size(); }
  const YamlNode& key(std::size_t i) const { return items[2 * i]; }
  const YamlNode& value(std::size_t i) const { return items[2 * i + 1]; }
};

/// What read_yaml_tree read.
struct YamlTree {
  std::optional<YamlNode> root;  ///< absent for an empty document
  /// True when the document read is whole and can be checked; false after a YAML syntax error, which
  /// cuts the tree short (messages about what is missing from it would be wrong).
  bool complete = false;
};

/// Receives an error of the YAML text at a position.
using YamlErrorSink = std::function<void(kb::SourcePosition, std::string)>;

/// Builds the tree of `text`, which holds one YAML document. Aliases and explicit tags, a second
/// document, nesting deeper than the scenario allows and YAML syntax errors go to `error`.
YamlTree read_yaml_tree(std::string_view text, const YamlErrorSink& error);

}  // namespace interrap::domains
