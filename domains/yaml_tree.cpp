#include "domains/yaml_tree.h"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/exceptions.h>
#include <yaml-cpp/mark.h>
#include <yaml-cpp/parser.h>

#include <sstream>
#include <utility>

namespace interrap::domains {
namespace {

using kb::SourcePosition;

// kMaxNesting: lists and mappings nest at most this deep. A scenario nests four deep (dock > walls >
// wall > number); the bound stops deep input before yaml-cpp's recursion and gives it a clear message.
constexpr int kMaxNesting = 16;

SourcePosition position_of(const YAML::Mark& mark) {
  if (mark.is_null() || mark.line < 0 || mark.column < 0) return {};
  return {static_cast<std::uint32_t>(mark.line) + 1, static_cast<std::uint32_t>(mark.column) + 1};
}

// Thrown by the builder to stop yaml-cpp at input the scenario reader refuses outright.
struct Refused {
  SourcePosition position;
  std::string message;
  bool tree_complete = false;  ///< true when the document read so far is whole and can be checked
};

// Builds the YamlNode tree from yaml-cpp's events. The event interface (rather than YAML::Node) gives
// every node's position, sees duplicate keys and aliases, and stops at a second document instead of
// ignoring it.
class TreeBuilder : public YAML::EventHandler {
 public:
  TreeBuilder(std::string_view text, const YamlErrorSink& errors) : text_(text), errors_(errors) {}

  std::optional<YamlNode>& root() { return root_; }

  void OnDocumentStart(const YAML::Mark& mark) override {
    if (documents_++ > 0)
      throw Refused{position_of(mark), "a second YAML document: a scenario file holds exactly one", true};
  }
  void OnDocumentEnd() override {}

  void OnNull(const YAML::Mark& mark, YAML::anchor_t) override {
    YamlNode n = leaf(YamlNode::Kind::null, mark);
    if (!open_.empty() && open_.back()->kind == YamlNode::Kind::list) n.position = before(mark);
    add(std::move(n));
  }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override {
    errors_(position_of(mark), "aliases are not supported in a scenario: write the value out");
    add(leaf(YamlNode::Kind::invalid, mark));
  }
  void OnScalar(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t,
                const std::string& value) override {
    check_tag(mark, tag);
    YamlNode n = leaf(YamlNode::Kind::scalar, mark);
    n.text = value;
    add(std::move(n));
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {
    check_tag(mark, tag);
    open(leaf(YamlNode::Kind::list, mark), mark);
  }
  void OnSequenceEnd() override { open_.pop_back(); }
  void OnMapStart(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {
    check_tag(mark, tag);
    open(leaf(YamlNode::Kind::mapping, mark), mark);
  }
  void OnMapEnd() override { open_.pop_back(); }

 private:
  static YamlNode leaf(YamlNode::Kind kind, const YAML::Mark& mark) {
    YamlNode n;
    n.kind = kind;
    n.position = position_of(mark);
    return n;
  }

  // yaml-cpp marks a missing list item where the next token starts, often on a later line; the dash
  // that announced it is the last character before the mark, so the item is reported there.
  SourcePosition before(const YAML::Mark& mark) const {
    if (mark.pos <= 0 || static_cast<std::size_t>(mark.pos) > text_.size() || mark.line < 0)
      return position_of(mark);
    auto pos = static_cast<std::size_t>(mark.pos);
    int line = mark.line;
    while (pos > 0 && (text_[pos - 1] == ' ' || text_[pos - 1] == '\t' || text_[pos - 1] == '\n' ||
                       text_[pos - 1] == '\r')) {
      if (text_[pos - 1] == '\n') --line;
      --pos;
    }
    if (pos == 0 || line < 0) return position_of(mark);
    const std::size_t line_start = text_.rfind('\n', pos - 1);
    const std::size_t column = line_start == std::string_view::npos ? pos : pos - line_start - 1;
    return {static_cast<std::uint32_t>(line) + 1, static_cast<std::uint32_t>(column)};
  }

  // yaml-cpp gives "?" for a plain node and "!" for a quoted one; anything else is an explicit tag.
  void check_tag(const YAML::Mark& mark, const std::string& tag) {
    if (tag == "?" || tag == "!" || tag.empty()) return;
    constexpr std::string_view kCore = "tag:yaml.org,2002:";
    const std::string shown = tag.starts_with(kCore) ? "!!" + tag.substr(kCore.size()) : tag;
    errors_(position_of(mark), "tags are not supported in a scenario, found '" + shown + "'");
  }

  // Appends `n` to the open container. A null value of a mapping takes its key's position: `shelves:`
  // with nothing after it is reported where the key is, not on the next line.
  YamlNode* add(YamlNode n) {
    if (open_.empty()) {
      root_ = std::move(n);
      return &*root_;
    }
    YamlNode& parent = *open_.back();
    if (n.kind == YamlNode::Kind::null && parent.kind == YamlNode::Kind::mapping &&
        parent.items.size() % 2 == 1)
      n.position = parent.items.back().position;
    parent.items.push_back(std::move(n));
    return &parent.items.back();
  }

  // A container stays open until its end event; pointers into the tree stay valid meanwhile because
  // only the innermost open container grows.
  void open(YamlNode n, const YAML::Mark& mark) {
    if (static_cast<int>(open_.size()) >= kMaxNesting)
      throw Refused{position_of(mark), "lists and mappings nest deeper than " + std::to_string(kMaxNesting) +
                                           " levels: a scenario nests at most four"};
    open_.push_back(add(std::move(n)));
  }

  std::string_view text_;
  const YamlErrorSink& errors_;
  std::optional<YamlNode> root_;
  std::vector<YamlNode*> open_;
  int documents_ = 0;
};

}  // namespace

YamlTree read_yaml_tree(std::string_view text, const YamlErrorSink& error) {
  TreeBuilder builder(text, error);
  YamlTree tree;
  try {
    std::istringstream in{std::string(text)};
    YAML::Parser parser(in);
    if (parser.HandleNextDocument(builder)) parser.HandleNextDocument(builder);
    tree.complete = true;
  } catch (const Refused& refused) {
    error(refused.position, refused.message);
    tree.complete = refused.tree_complete;
  } catch (const YAML::Exception& e) {
    const SourcePosition p = position_of(e.mark);
    error(p.known() ? p : SourcePosition{1, 1}, "invalid YAML: " + e.msg);
  } catch (const std::exception& e) {
    error({1, 1}, std::string("cannot parse the file: ") + e.what());
  }
  tree.root = std::move(builder.root());
  return tree;
}

}  // namespace interrap::domains
