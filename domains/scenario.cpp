#include "domains/scenario.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <span>
#include <sstream>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "domains/yaml_tree.h"
#include "kb/input_file.h"
#include "kb/spelling.h"

namespace interrap::domains {

// Headings and cells ------------------------------------------------------------------------------

std::string_view to_string(Heading h) {
  switch (h) {
    case Heading::north:
      return "north";
    case Heading::east:
      return "east";
    case Heading::south:
      return "south";
    case Heading::west:
      return "west";
  }
  return "north";
}

double heading_angle(Heading h) {
  switch (h) {
    case Heading::east:
      return 0.0;
    case Heading::north:
      return std::numbers::pi / 2;
    case Heading::west:
      return std::numbers::pi;
    case Heading::south:
      return -std::numbers::pi / 2;
  }
  return 0.0;
}

std::optional<Heading> parse_heading(std::string_view text) {
  for (Heading h : {Heading::north, Heading::east, Heading::south, Heading::west}) {
    if (text == to_string(h)) return h;
  }
  return std::nullopt;
}

// Linear, not a binary search: tests and tools build scenarios by hand with walls in any order.
bool Scenario::is_wall(Cell c) const {
  return std::find(walls.begin(), walls.end(), c) != walls.end();
}

bool Scenario::is_floor(Cell c) const {
  return inside(c) && !is_wall(c) && shelf_at(c) == nullptr && truck_at(c) == nullptr;
}

const Shelf* Scenario::shelf_at(Cell c) const {
  auto it = std::find_if(shelves.begin(), shelves.end(), [&](const Shelf& s) { return s.cell == c; });
  return it == shelves.end() ? nullptr : &*it;
}

const Truck* Scenario::truck_at(Cell c) const {
  auto it = std::find_if(trucks.begin(), trucks.end(), [&](const Truck& t) { return t.bay == c; });
  return it == trucks.end() ? nullptr : &*it;
}

namespace {

using kb::SourcePosition;

// kMaxScenarioBytes: a scenario file is at most 8 MiB. The most forklifts a scenario may have, with as
// many orders, take about 1 MiB; a larger file is a mistake, and the bound keeps the parser's memory
// bounded (about 64 bytes per YAML node).
constexpr std::size_t kMaxScenarioBytes = 8u << 20;
// kMaxErrors: after this many errors the rest is not reported. Nobody reads further, and the bound keeps
// the cost of the error path (did-you-mean searches) bounded on a hostile file.
constexpr std::size_t kMaxErrors = 200;
// kMaxIdentifierLength: ids and goods names become knowledge-base symbols; a longer one is a mistake.
constexpr std::size_t kMaxIdentifierLength = 64;
// kMaxSeconds: times (time limit, release, departure) are at most 10,000,000 s of simulated time, about
// 116 days; the longest benchmark run is an hour, so a larger number is a typo.
constexpr double kMaxSeconds = 1e7;
// kMaxCapacity: a shelf or truck holds at most this many boxes; KB queries over a place's goods are linear.
constexpr std::int64_t kMaxCapacity = 10000;
// kMaxPerceptionRange: a forklift perceives at most this many cells around itself; beyond that perception
// is no longer local, and the grid world's cost per step grows with the square of the range.
constexpr std::int64_t kMaxPerceptionRange = 64;
// kMaxCellSize: metres per cell. The KHEPERA robot is 55 mm across (K-Team, Khepera User Manual 5.02);
// a cell of more than 10 m is a typo for centimetres or millimetres.
constexpr double kMaxCellSize = 10.0;

std::string at_text(SourcePosition p) {
  return std::to_string(p.line) + ":" + std::to_string(p.column);
}

bool before(SourcePosition a, SourcePosition b) {
  return a.line < b.line || (a.line == b.line && a.column < b.column);
}

// The errors of one file in the order found. After kMaxErrors the rest are dropped, and a last error
// says so.
class ErrorList {
 public:
  void add(SourcePosition position, std::string message) {
    if (full()) {
      dropped_ = true;
      return;
    }
    items_.emplace_back(position, std::move(message));
  }
  bool full() const { return items_.size() >= kMaxErrors; }
  // The checks stopped early because the list is full.
  void stop() { dropped_ = true; }
  bool empty() const { return items_.empty(); }

  // Moves the errors into `diagnostics`, sorted by position as a reader goes through the file.
  void report(const std::string& file, kb::Diagnostics& diagnostics) {
    std::stable_sort(items_.begin(), items_.end(),
                     [](const auto& a, const auto& b) { return before(a.first, b.first); });
    for (auto& [position, message] : items_)
      diagnostics.error(file, position, std::move(message));
    if (dropped_) {
      diagnostics.error(file, items_.back().first,
                        "too many errors: stopping after " + std::to_string(kMaxErrors) + " errors");
    }
  }

 private:
  std::vector<std::pair<SourcePosition, std::string>> items_;
  bool dropped_ = false;
};

// Checks that `text` is UTF-8 text YAML may hold (its printable characters, tab, line feed, carriage
// return); the first offending byte is reported, since binary input is one mistake, not thousands.
std::optional<std::pair<SourcePosition, std::string>> check_text(std::string_view text) {
  std::uint32_t line = 1, column = 1;
  for (std::size_t i = 0; i < text.size();) {
    const auto byte = static_cast<unsigned char>(text[i]);
    std::size_t length = 1;
    std::uint32_t code = byte;
    if (byte >= 0x80) {
      length = byte >= 0xf0 && byte < 0xf5   ? 4
               : byte >= 0xe0 && byte < 0xf0 ? 3
               : byte >= 0xc2 && byte < 0xe0 ? 2
                                             : 0;
      bool valid = length != 0 && i + length <= text.size();
      if (valid) {
        code = byte & (0x7f >> length);
        for (std::size_t k = 1; k < length; ++k) {
          const auto next = static_cast<unsigned char>(text[i + k]);
          valid = valid && (next & 0xc0) == 0x80;
          code = (code << 6) | (next & 0x3f);
        }
        // Overlong forms, surrogates and code points beyond Unicode are not UTF-8.
        const std::uint32_t smallest = length == 2 ? 0x80 : length == 3 ? 0x800 : 0x10000;
        valid = valid && code >= smallest && code <= 0x10ffff && !(code >= 0xd800 && code <= 0xdfff);
      }
      if (!valid) {
        char hex[8];
        std::snprintf(hex, sizeof hex, "0x%02x", byte);
        return std::pair{SourcePosition{line, column},
                         "byte " + std::string(hex) + " is not UTF-8: a scenario is a UTF-8 text file"};
      }
    }
    const bool printable = code == '\t' || code == '\n' || code == '\r' ||
                           (code >= 0x20 && code != 0x7f && code < 0x80) || code == 0x85 ||
                           (code >= 0xa0 && code != 0xfffe && code != 0xffff);
    if (!printable) {
      char hex[16];
      std::snprintf(hex, sizeof hex, code < 0x100 ? "0x%02x" : "U+%04X", code);
      return std::pair{SourcePosition{line, column},
                       "character " + std::string(hex) + " is not allowed in YAML text"};
    }
    if (code == '\n') {
      ++line;
      column = 1;
    } else {
      column += static_cast<std::uint32_t>(length);
    }
    i += length;
  }
  return std::nullopt;
}

// A decimal integer as written: an optional sign, then digits only (no 0x, no 1_000).
struct Decimal {
  bool negative = false;
  std::uint64_t magnitude = 0;
  bool overflow = false;  ///< more than 2^64 - 1
};

std::optional<Decimal> parse_decimal(std::string_view text) {
  Decimal d;
  if (!text.empty() && (text.front() == '-' || text.front() == '+')) {
    d.negative = text.front() == '-';
    text.remove_prefix(1);
  }
  if (text.empty() || text.find_first_not_of("0123456789") != std::string_view::npos) return std::nullopt;
  d.overflow = std::from_chars(text.data(), text.data() + text.size(), d.magnitude).ec != std::errc();
  return d;
}

// The scenario reader -------------------------------------------------------------------------------

constexpr std::array<std::string_view, 5> kKeywords{"and", "or", "not", "true", "false"};

constexpr std::array<std::string_view, 10> kScenarioKeys{
    "name",    "seed",   "time_limit", "perception_range", "dock",
    "shelves", "trucks", "forklifts",  "orders",           "faults"};
constexpr std::array<std::string_view, 4> kDockKeys{"size", "cell_size", "walls", "lines"};
constexpr std::array<std::string_view, 4> kShelfKeys{"id", "at", "goods", "capacity"};
constexpr std::array<std::string_view, 5> kTruckKeys{"id", "bay", "goods", "capacity", "leaves"};
constexpr std::array<std::string_view, 3> kForkliftKeys{"id", "at", "heading"};
constexpr std::array<std::string_view, 6> kOrderKeys{"id", "load", "unload", "goods", "shelf", "release"};
constexpr std::array<std::string_view, 4> kHeadings{"north", "east", "south", "west"};
// A fault's kind is the key that names what fails; Fault::Kind in this order.
constexpr std::array<std::string_view, 7> kFaultKinds{
    "crash", "wheel_stops", "sensor_dead", "sensor_noise", "drop_messages", "delay_messages", "truck_leaves"};
constexpr std::array<std::string_view, 13> kFaultKeys{
    "crash", "wheel_stops", "sensor_dead", "sensor_noise", "drop_messages", "delay_messages", "truck_leaves",
    "at",    "wheel",       "sensor",      "amplitude",    "from",          "until"};
constexpr std::array<std::string_view, 2> kWheels{"left", "right"};
static_assert(kMaxFaultTime == kMaxSeconds, "fault times have the scenario's bound on times");

// A cell as written: its coordinates (clamped when they overflow) and its text, for messages.
struct WrittenCell {
  std::int64_t x = 0;
  std::int64_t y = 0;
  std::string text;
  SourcePosition position;
};

// What stands on a cell, for messages about two things on one cell.
struct Occupant {
  std::string label;  ///< "shelf 's1'"
  SourcePosition position;
};

enum class Ground : std::uint8_t { floor, wall, shelf, truck };

// The inclusive rectangle of one `walls` entry.
struct WallRectangle {
  int x0, y0, x1, y1;
};

// Checks the tree against the schema of docs/scenario.md and fills the Scenario.
class ScenarioReader {
 public:
  explicit ScenarioReader(ErrorList& errors) : errors_(errors) {}

  void read(const YamlNode& root, Scenario& s) {
    scenario_ = &s;
    if (root.kind != YamlNode::Kind::mapping) {
      error(root.position,
            "a scenario is a mapping with keys such as 'dock' and 'forklifts', found " + describe(root));
      return;
    }
    const Fields top = fields(root, kScenarioKeys, "the scenario");
    if (const YamlNode* n = top.get("name")) {
      if (auto text = read_text(*n)) s.name = *text;
    }
    if (const YamlNode* n = top.get("seed")) {
      if (auto seed = read_seed(*n)) s.seed = *seed;
    }
    if (const YamlNode* n = top.get("time_limit")) {
      if (auto t = read_number(*n, "time_limit", 0, kMaxSeconds, true)) s.time_limit = *t;
    }
    if (const YamlNode* n = top.get("perception_range")) {
      if (auto r = read_integer(*n, "perception_range", 1, kMaxPerceptionRange))
        s.perception_range = static_cast<int>(*r);
    }
    if (const YamlNode* n = top.require("dock", "the scenario")) read_dock(*n);
    if (const YamlNode* n = top.get("shelves"))
      read_list(*n, [&](const YamlNode& item, std::size_t i) { read_shelf(item, i); });
    if (const YamlNode* n = top.get("trucks"))
      read_list(*n, [&](const YamlNode& item, std::size_t i) { read_truck(item, i); });
    if (const YamlNode* n = top.require("forklifts", "the scenario")) read_forklifts(*n);
    if (const YamlNode* n = top.get("orders"))
      read_list(*n, [&](const YamlNode& item, std::size_t i) { read_order(item, i); });
    if (const YamlNode* n = top.get("faults")) read_faults(*n);
    check_lines();
    check_reachability();
  }

 private:
  // Diagnostics --------------------------------------------------------------------------------------

  void error(SourcePosition position, std::string message) { errors_.add(position, std::move(message)); }

  // How a node is named in "found ...": a scalar by its (shortened) text, a container by its kind.
  static std::string describe(const YamlNode& n) {
    switch (n.kind) {
      case YamlNode::Kind::null:
        return "nothing";
      case YamlNode::Kind::list:
        return n.items.empty() ? "an empty list" : "a list";
      case YamlNode::Kind::mapping:
        return "a mapping";
      case YamlNode::Kind::invalid:
        return "an invalid value";
      case YamlNode::Kind::scalar:
        break;
    }
    std::string shown;
    for (char c : n.text) {
      // Cut after 40 bytes, but not inside a UTF-8 sequence.
      if (shown.size() >= 40 && (static_cast<unsigned char>(c) & 0xc0) != 0x80) {
        shown += "...";
        break;
      }
      if (c == '\n') {
        shown += "\\n";
      } else if (c == '\t') {
        shown += "\\t";
      } else {
        shown += c;
      }
    }
    return "'" + shown + "'";
  }

  // As describe(), with a list's length: "a list of 3 values".
  static std::string describe_length(const YamlNode& n) {
    if (n.kind != YamlNode::Kind::list || n.items.empty()) return describe(n);
    return "a list of " + std::to_string(n.items.size()) + (n.items.size() == 1 ? " value" : " values");
  }

  // Mappings ------------------------------------------------------------------------------------------

  // The values of one mapping by key, after reporting unknown and duplicate keys.
  struct Fields {
    std::span<const std::string_view> allowed;
    std::vector<const YamlNode*> keys;
    std::vector<const YamlNode*> values;
    SourcePosition position;
    ScenarioReader* reader = nullptr;

    std::size_t index(std::string_view key) const {
      return static_cast<std::size_t>(std::find(allowed.begin(), allowed.end(), key) - allowed.begin());
    }
    const YamlNode* get(std::string_view key) const { return values[index(key)]; }
    const YamlNode* key_node(std::string_view key) const { return keys[index(key)]; }
    // The value of a key the mapping must have; reports it missing otherwise.
    const YamlNode* require(std::string_view key, const std::string& context) const {
      const YamlNode* n = get(key);
      if (n == nullptr) reader->error(position, "missing key '" + std::string(key) + "' in " + context);
      return n;
    }
  };

  Fields fields(const YamlNode& map, std::span<const std::string_view> allowed, const std::string& context) {
    Fields f{allowed, std::vector<const YamlNode*>(allowed.size()),
             std::vector<const YamlNode*>(allowed.size()), map.position, this};
    for (std::size_t i = 0; i < map.size(); ++i) {
      const YamlNode& key = map.key(i);
      if (key.kind == YamlNode::Kind::invalid) continue;
      if (key.kind != YamlNode::Kind::scalar) {
        error(key.position, "expected a key name, found " + describe(key));
        continue;
      }
      const std::size_t index = f.index(key.text);
      if (index == allowed.size()) {
        error(key.position,
              "unknown key " + describe(key) + " in " + context + kb::did_you_mean(key.text, allowed));
        continue;
      }
      if (f.keys[index] != nullptr) {
        error(key.position,
              "duplicate key '" + key.text + "' (first at " + at_text(f.keys[index]->position) + ")");
        continue;
      }
      f.keys[index] = &key;
      f.values[index] = &map.value(i);
    }
    return f;
  }

  // Calls `read_item(item, index)` for each item of a list.
  template <typename ReadItem>
  void read_list(const YamlNode& n, ReadItem read_item) {
    if (n.kind == YamlNode::Kind::invalid) return;
    if (n.kind != YamlNode::Kind::list) {
      error(n.position, "expected a list, found " + describe(n));
      return;
    }
    for (std::size_t i = 0; i < n.items.size(); ++i) {
      if (errors_.full()) {
        errors_.stop();
        return;
      }
      read_item(n.items[i], i);
    }
  }

  bool expect_mapping(const YamlNode& n, const std::string& what) {
    if (n.kind == YamlNode::Kind::mapping) return true;
    if (n.kind != YamlNode::Kind::invalid)
      error(n.position, "expected " + what + " (a mapping), found " + describe(n));
    return false;
  }

  // Scalars -------------------------------------------------------------------------------------------

  std::optional<std::string> read_text(const YamlNode& n) {
    if (n.kind == YamlNode::Kind::scalar) return n.text;
    if (n.kind != YamlNode::Kind::invalid) error(n.position, "expected a text, found " + describe(n));
    return std::nullopt;
  }

  // "'what' must be between min and max, found text"
  void out_of_range(const YamlNode& n, std::string_view what, std::string min, std::string max) {
    error(n.position,
          "'" + std::string(what) + "' must be between " + min + " and " + max + ", found " + n.text);
  }

  // An integer written in decimal; "expected an integer" for anything else. Overflow is out of range.
  std::optional<std::int64_t> read_integer(const YamlNode& n, std::string_view what, std::int64_t min,
                                           std::int64_t max) {
    if (n.kind == YamlNode::Kind::invalid) return std::nullopt;
    const auto d = n.kind == YamlNode::Kind::scalar ? parse_decimal(n.text) : std::nullopt;
    if (!d) {
      error(n.position, "expected an integer, found " + describe(n));
      return std::nullopt;
    }
    constexpr auto kLargest = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
    const bool fits = !d->overflow && d->magnitude <= kLargest;
    const std::int64_t value =
        d->negative ? -static_cast<std::int64_t>(d->magnitude) : static_cast<std::int64_t>(d->magnitude);
    if (!fits || value < min || value > max) {
      out_of_range(n, what, std::to_string(min), std::to_string(max));
      return std::nullopt;
    }
    return value;
  }

  static std::string number_text(double v) {
    if (v == std::floor(v) && std::fabs(v) < 1e15) return std::to_string(static_cast<std::int64_t>(v));
    std::ostringstream s;
    s << v;
    return s.str();
  }

  // A finite number, integer or decimal. With `above_min`, `min` itself is out of range.
  std::optional<double> read_number(const YamlNode& n, std::string_view what, double min, double max,
                                    bool above_min = false) {
    if (n.kind == YamlNode::Kind::invalid) return std::nullopt;
    if (n.kind == YamlNode::Kind::scalar) {
      std::string_view text = n.text;
      if (text.size() > 1 && text[0] == '+' && text[1] != '-') text.remove_prefix(1);
      double value = 0;
      const auto [end, ec] =
          std::from_chars(text.data(), text.data() + text.size(), value, std::chars_format::general);
      const bool digits_only =
          !text.empty() && text.find_first_not_of("0123456789.eE-+") == std::string_view::npos;
      if (end == text.data() + text.size() && digits_only) {
        const bool below = above_min ? value <= min : value < min;
        if (ec == std::errc::result_out_of_range || below || value > max) {
          if (above_min) {
            error(n.position, "'" + std::string(what) + "' must be greater than " + number_text(min) +
                                  " and at most " + number_text(max) + ", found " + n.text);
          } else {
            out_of_range(n, what, number_text(min), number_text(max));
          }
          return std::nullopt;
        }
        if (ec == std::errc()) return value;
      }
    }
    error(n.position, "expected a number, found " + describe(n));
    return std::nullopt;
  }

  std::optional<std::uint64_t> read_seed(const YamlNode& n) {
    if (n.kind == YamlNode::Kind::invalid) return std::nullopt;
    const auto d = n.kind == YamlNode::Kind::scalar ? parse_decimal(n.text) : std::nullopt;
    if (!d) {
      error(n.position, "expected an integer, found " + describe(n));
      return std::nullopt;
    }
    if (d->overflow || (d->negative && d->magnitude != 0)) {
      out_of_range(n, "seed", "0", std::to_string(std::numeric_limits<std::uint64_t>::max()));
      return std::nullopt;
    }
    return d->magnitude;
  }

  // An id or goods name (`noun`: "id", "goods name", "truck id"): a knowledge-base symbol, so
  // [a-z][a-z0-9_]* and not a keyword of formulas.
  std::optional<std::string> read_identifier(const YamlNode& n, std::string_view noun) {
    if (n.kind == YamlNode::Kind::invalid) return std::nullopt;
    const std::string a_noun = (noun.front() == 'i' ? "an " : "a ") + std::string(noun);
    if (n.kind != YamlNode::Kind::scalar) {
      error(n.position, "expected " + a_noun + ", found " + describe(n));
      return std::nullopt;
    }
    const std::string& t = n.text;
    const bool valid =
        !t.empty() && t.front() >= 'a' && t.front() <= 'z' && std::all_of(t.begin(), t.end(), [](char c) {
          return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
        });
    if (!valid) {
      error(n.position, describe(n) + " is not a valid " + std::string(noun) +
                            ": use lower-case letters, digits and '_', starting with a letter");
      return std::nullopt;
    }
    if (t.size() > kMaxIdentifierLength) {
      error(n.position, "the " + std::string(noun) + " " + describe(n) + " is longer than " +
                            std::to_string(kMaxIdentifierLength) + " characters");
      return std::nullopt;
    }
    if (std::find(kKeywords.begin(), kKeywords.end(), t) != kKeywords.end()) {
      error(n.position, "'" + t + "' is a keyword of knowledge-base formulas and cannot be " + a_noun);
      return std::nullopt;
    }
    return t;
  }

  // A list of goods names.
  std::optional<std::vector<std::string>> read_goods(const YamlNode& n) {
    if (n.kind == YamlNode::Kind::invalid) return std::nullopt;
    if (n.kind != YamlNode::Kind::list) {
      error(n.position, "expected a list of goods, found " + describe(n));
      return std::nullopt;
    }
    std::vector<std::string> goods;
    bool ok = true;
    for (const YamlNode& item : n.items) {
      auto name = read_identifier(item, "goods name");
      ok = ok && name.has_value();
      if (name) goods.push_back(std::move(*name));
    }
    if (!ok) return std::nullopt;
    return goods;
  }

  // A list of `count` integers, for cells, sizes, wall rectangles and lines. `shape` names it in messages.
  std::optional<std::vector<WrittenCell>> read_points(const YamlNode& n, std::span<const std::size_t> counts,
                                                      std::string_view shape) {
    if (n.kind == YamlNode::Kind::invalid) return std::nullopt;
    const bool fits = n.kind == YamlNode::Kind::list &&
                      std::find(counts.begin(), counts.end(), n.items.size()) != counts.end();
    if (!fits) {
      error(n.position, "expected " + std::string(shape) + ", found " + describe_length(n));
      return std::nullopt;
    }
    const auto nested = std::find_if(n.items.begin(), n.items.end(), [](const YamlNode& item) {
      return item.kind == YamlNode::Kind::list || item.kind == YamlNode::Kind::mapping;
    });
    if (nested != n.items.end()) {
      error(n.position, "expected " + std::string(shape) + ", found a list holding " + describe(*nested));
      return std::nullopt;
    }
    std::vector<WrittenCell> points;
    bool ok = true;
    for (std::size_t i = 0; i + 1 < n.items.size(); i += 2) {
      auto x = read_coordinate(n.items[i]);
      auto y = read_coordinate(n.items[i + 1]);
      ok = ok && x && y;
      if (x && y)
        points.push_back(WrittenCell{*x, *y, "[" + n.items[i].text + ", " + n.items[i + 1].text + "]",
                                     n.items[i].position});
    }
    if (!ok) return std::nullopt;
    return points;
  }

  // A coordinate: any integer (clamped when it is huge, so that it is reported as outside the dock).
  std::optional<std::int64_t> read_coordinate(const YamlNode& n) {
    if (n.kind == YamlNode::Kind::invalid) return std::nullopt;
    const auto d = n.kind == YamlNode::Kind::scalar ? parse_decimal(n.text) : std::nullopt;
    if (!d) {
      error(n.position, "expected an integer, found " + describe(n));
      return std::nullopt;
    }
    constexpr std::uint64_t kHuge = std::uint64_t{1} << 62;
    const auto magnitude = static_cast<std::int64_t>(d->overflow ? kHuge : std::min(d->magnitude, kHuge));
    return d->negative ? -magnitude : magnitude;
  }

  // A single cell [x, y] inside the dock; `what` starts the message when it is not ("shelf 's1' at").
  std::optional<Cell> read_cell(const YamlNode& n, const std::string& what) {
    static constexpr std::array<std::size_t, 1> kTwo{2};
    auto points = read_points(n, kTwo, "a cell [x, y]");
    if (!points) return std::nullopt;
    return inside_dock(points->front(), n.position, what);
  }

  std::optional<Cell> inside_dock(const WrittenCell& c, SourcePosition position, const std::string& what) {
    if (!dock_known_) return std::nullopt;
    if (c.x < 0 || c.y < 0 || c.x >= scenario_->width || c.y >= scenario_->height) {
      error(position, what + " " + c.text + " is outside the dock of " + dock_text() + " cells");
      return std::nullopt;
    }
    return Cell{static_cast<int>(c.x), static_cast<int>(c.y)};
  }

  std::string dock_text() const {
    return std::to_string(scenario_->width) + " x " + std::to_string(scenario_->height);
  }

  static std::string cell_text(Cell c) {
    return "[" + std::to_string(c.x) + ", " + std::to_string(c.y) + "]";
  }

  // Ids -------------------------------------------------------------------------------------------------

  // Reads the `id` of a shelf, truck, forklift or order; every id names one thing of the scenario, since
  // they all become symbols of the same knowledge base.
  std::optional<std::string> read_id(const Fields& f, std::string_view kind, const std::string& context) {
    const YamlNode* n = f.require("id", context);
    if (n == nullptr) return std::nullopt;
    auto id = read_identifier(*n, "id");
    if (!id) return std::nullopt;
    auto [it, inserted] = ids_.try_emplace(*id, Owner{std::string(kind), f.position});
    if (!inserted) {
      error(n->position, "duplicate id '" + *id + "' (first used by the " + it->second.kind + " at " +
                             at_text(it->second.position) + ")");
      return std::nullopt;
    }
    return id;
  }

  static std::string label(std::string_view kind, const std::optional<std::string>& id, std::size_t index) {
    if (id) return std::string(kind) + " '" + *id + "'";
    return std::string(kind) + " #" + std::to_string(index + 1);
  }

  // The dock ------------------------------------------------------------------------------------------

  void read_dock(const YamlNode& n) {
    if (!expect_mapping(n, "the dock")) return;
    const Fields f = fields(n, kDockKeys, "'dock'");
    if (const YamlNode* size = f.require("size", "'dock'")) read_size(*size);
    if (const YamlNode* cell_size = f.get("cell_size")) {
      if (auto v = read_number(*cell_size, "cell_size", 0, kMaxCellSize, true)) scenario_->cell_size = *v;
    }
    if (dock_known_) {
      ground_.assign(static_cast<std::size_t>(scenario_->width) * static_cast<std::size_t>(scenario_->height),
                     Ground::floor);
    }
    std::vector<WallRectangle> rectangles;
    if (const YamlNode* walls = f.get("walls"); walls != nullptr && !flat_list(*walls, "walls")) {
      read_list(*walls, [&](const YamlNode& item, std::size_t) {
        if (auto r = read_wall(item)) rectangles.push_back(*r);
      });
    }
    if (dock_known_) draw_walls(rectangles);
    if (const YamlNode* lines = f.get("lines"); lines != nullptr && !flat_list(*lines, "lines")) {
      read_list(*lines, [&](const YamlNode& item, std::size_t) { read_line(item); });
    }
  }

  // A list of numbers where a list of walls or lines belongs is one wall or line without its enclosing
  // list: one error saying so, rather than one per number. True when it reported that.
  bool flat_list(const YamlNode& n, std::string_view key) {
    const bool flat = n.kind == YamlNode::Kind::list && !n.items.empty() &&
                      std::all_of(n.items.begin(), n.items.end(),
                                  [](const YamlNode& item) { return item.kind == YamlNode::Kind::scalar; });
    if (flat) {
      std::string written;
      for (const YamlNode& item : n.items)
        written += (written.empty() ? "" : ", ") + item.text;
      error(n.position, "'" + std::string(key) + "' is a list of lists, found a list of numbers: write [[" +
                            written + "]] for one");
    }
    return flat;
  }

  void read_size(const YamlNode& n) {
    if (n.kind == YamlNode::Kind::invalid) return;
    if (n.kind != YamlNode::Kind::list || n.items.size() != 2) {
      error(n.position, "expected a size [width, height], found " + describe_length(n));
      return;
    }
    auto width = read_integer(n.items[0], "width", 1, kMaxCells);
    auto height = read_integer(n.items[1], "height", 1, kMaxCells);
    if (!width || !height) return;
    if (*width * *height > kMaxCells) {
      error(n.position, "a dock of " + std::to_string(*width) + " x " + std::to_string(*height) + " has " +
                            std::to_string(*width * *height) + " cells; at most " +
                            std::to_string(kMaxCells) + " are allowed");
      return;
    }
    scenario_->width = static_cast<int>(*width);
    scenario_->height = static_cast<int>(*height);
    dock_known_ = true;
  }

  std::optional<WallRectangle> read_wall(const YamlNode& n) {
    static constexpr std::array<std::size_t, 2> kCounts{2, 4};
    auto points = read_points(n, kCounts, "a wall [x, y] or [x0, y0, x1, y1]");
    if (!points || !dock_known_) return std::nullopt;
    std::vector<Cell> corners;
    for (const WrittenCell& p : *points) {
      if (auto c = inside_dock(p, p.position, points->size() == 1 ? "wall" : "wall corner"))
        corners.push_back(*c);
    }
    if (corners.size() != points->size()) return std::nullopt;
    const Cell a = corners.front(), b = corners.back();
    return WallRectangle{std::min(a.x, b.x), std::min(a.y, b.y), std::max(a.x, b.x), std::max(a.y, b.y)};
  }

  std::size_t index_of(Cell c) const {
    return static_cast<std::size_t>(c.y) * static_cast<std::size_t>(scenario_->width) +
           static_cast<std::size_t>(c.x);
  }

  // Marks the wall rectangles in one sweep over the rows: each adds +1 at its lower-left corner and -1
  // past its right and top edges (a 2-D difference array, summed one row at a time), so the cost is one
  // pass over the dock however many and however large the rectangles are.
  void draw_walls(const std::vector<WallRectangle>& rectangles) {
    if (rectangles.empty()) return;
    struct Change {
      int y, x, delta;
    };
    std::vector<Change> changes;
    changes.reserve(4 * rectangles.size());
    for (const WallRectangle& r : rectangles) {
      changes.push_back({r.y0, r.x0, 1});
      changes.push_back({r.y0, r.x1 + 1, -1});
      changes.push_back({r.y1 + 1, r.x0, -1});
      changes.push_back({r.y1 + 1, r.x1 + 1, 1});
    }
    std::sort(changes.begin(), changes.end(), [](const Change& a, const Change& b) { return a.y < b.y; });
    const int width = scenario_->width, height = scenario_->height;
    std::vector<int> column(static_cast<std::size_t>(width) + 1, 0);
    std::size_t next = 0;
    for (int y = 0; y < height && next < changes.size(); ++y) {
      for (; next < changes.size() && changes[next].y == y; ++next)
        column[static_cast<std::size_t>(changes[next].x)] += changes[next].delta;
      int covered = 0;
      for (int x = 0; x < width; ++x) {
        covered += column[static_cast<std::size_t>(x)];
        if (covered > 0) ground_[index_of({x, y})] = Ground::wall;
      }
    }
    // The walls in Cell order (by x, then y) by counting them per column: a comparison sort of a full
    // 4,096 x 4,096 dock's 16 million walls took most of the parse (20 s under the fuzzer's sanitizers).
    std::vector<std::size_t> first_of_column(static_cast<std::size_t>(width) + 1, 0);
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        if (ground_[index_of({x, y})] == Ground::wall) ++first_of_column[static_cast<std::size_t>(x) + 1];
      }
    }
    for (std::size_t x = 1; x < first_of_column.size(); ++x)
      first_of_column[x] += first_of_column[x - 1];
    scenario_->walls.resize(first_of_column.back());
    for (int y = 0; y < height; ++y) {  // rows in order, so each column's walls come out sorted by y
      for (int x = 0; x < width; ++x) {
        if (ground_[index_of({x, y})] == Ground::wall)
          scenario_->walls[first_of_column[static_cast<std::size_t>(x)]++] = {x, y};
      }
    }
  }

  void read_line(const YamlNode& n) {
    static constexpr std::array<std::size_t, 1> kFour{4};
    auto points = read_points(n, kFour, "a guiding line [x0, y0, x1, y1]");
    if (!points || !dock_known_) return;
    auto from = inside_dock((*points)[0], n.position, "guiding line end");
    auto to = inside_dock((*points)[1], n.position, "guiding line end");
    if (!from || !to) return;
    if (from->x != to->x && from->y != to->y) {
      error(n.position, "guiding line from " + cell_text(*from) + " to " + cell_text(*to) +
                            " is diagonal: its ends must share a row or a column");
      return;
    }
    if (*from == *to) {
      error(n.position,
            "guiding line starts and ends at " + cell_text(*from) + ": a line joins two different cells");
      return;
    }
    scenario_->lines.push_back(GuidingLine{*from, *to, n.position});
  }

  // Shelves, trucks, forklifts --------------------------------------------------------------------------

  // Checks that nothing stands on `cell` yet and claims it for `what`; false after reporting a conflict.
  // `verb` says how the thing stands there in a message ("stands on", "has its bay on", "starts on").
  bool claim(Cell cell, const std::string& what, std::string_view verb, SourcePosition position,
             Ground ground) {
    Ground& g = ground_[index_of(cell)];
    if (g == Ground::wall) {
      error(position, what + " " + std::string(verb) + " a wall at " + cell_text(cell));
      return false;
    }
    if (g != Ground::floor) {
      const Occupant& other = occupants_.at(index_of(cell));
      error(position, what + " " + std::string(verb) + " the cell " + cell_text(cell) + " of " + other.label +
                          " (at " + at_text(other.position) + ")");
      return false;
    }
    if (ground == Ground::floor) return true;
    g = ground;
    occupants_.emplace(index_of(cell), Occupant{what, position});
    return true;
  }

  std::optional<int> read_capacity(const Fields& f, int fallback) {
    const YamlNode* n = f.get("capacity");
    if (n == nullptr) return fallback;
    auto v = read_integer(*n, "capacity", 1, kMaxCapacity);
    if (!v) return std::nullopt;
    return static_cast<int>(*v);
  }

  // Goods at a place: a list no longer than the capacity.
  void read_stock(const Fields& f, const std::string& what, std::optional<int> capacity,
                  std::vector<std::string>& goods) {
    const YamlNode* n = f.get("goods");
    if (n == nullptr) return;
    auto list = read_goods(*n);
    if (!list) return;
    goods = std::move(*list);
    if (capacity && static_cast<int>(goods.size()) > *capacity) {
      error(n->position, what + " holds " + std::to_string(goods.size()) + " boxes but its capacity is " +
                             std::to_string(*capacity));
    }
  }

  void read_shelf(const YamlNode& n, std::size_t index) {
    if (!expect_mapping(n, "a shelf")) return;
    Shelf shelf;
    shelf.position = n.position;
    const Fields f = fields(n, kShelfKeys, "a shelf");
    const auto id = read_id(f, "shelf", "shelf #" + std::to_string(index + 1));
    const std::string what = label("shelf", id, index);
    std::optional<Cell> cell;
    if (const YamlNode* at = f.require("at", what)) cell = read_cell(*at, what + " at");
    if (cell && !claim(*cell, what, "stands on", f.get("at")->position, Ground::shelf)) cell.reset();
    const auto capacity = read_capacity(f, shelf.capacity);
    read_stock(f, what, capacity, shelf.goods);
    if (!id || !cell || !capacity) return;
    shelf.id = *id;
    shelf.cell = *cell;
    shelf.capacity = *capacity;
    scenario_->shelves.push_back(std::move(shelf));
  }

  bool on_edge(Cell c) const {
    return c.x == 0 || c.y == 0 || c.x == scenario_->width - 1 || c.y == scenario_->height - 1;
  }

  void read_truck(const YamlNode& n, std::size_t index) {
    if (!expect_mapping(n, "a truck")) return;
    Truck truck;
    truck.position = n.position;
    const Fields f = fields(n, kTruckKeys, "a truck");
    const auto id = read_id(f, "truck", "truck #" + std::to_string(index + 1));
    const std::string what = label("truck", id, index);
    std::optional<Cell> bay;
    if (const YamlNode* at = f.require("bay", what)) bay = read_cell(*at, "the bay of " + what + " at");
    if (bay && !on_edge(*bay)) {
      error(f.get("bay")->position, what + " has its bay at " + cell_text(*bay) +
                                        ", which is not on the dock's edge (x = 0, y = 0, x = " +
                                        std::to_string(scenario_->width - 1) +
                                        " or y = " + std::to_string(scenario_->height - 1) + ")");
      bay.reset();
    }
    if (bay && !claim(*bay, what, "has its bay on", f.get("bay")->position, Ground::truck)) bay.reset();
    const auto capacity = read_capacity(f, truck.capacity);
    read_stock(f, what, capacity, truck.goods);
    bool ok = true;
    if (const YamlNode* leaves = f.get("leaves")) {
      truck.leaves_at = read_number(*leaves, "leaves", 0, kMaxSeconds);
      ok = truck.leaves_at.has_value();
    }
    if (!id || !bay || !capacity || !ok) return;
    truck.id = *id;
    truck.bay = *bay;
    truck.capacity = *capacity;
    scenario_->trucks.push_back(std::move(truck));
  }

  void read_forklifts(const YamlNode& n) {
    if (n.kind == YamlNode::Kind::list && n.items.empty()) {
      error(n.position, "a scenario needs at least one forklift");
      all_forklifts_placed_ = false;
      return;
    }
    if (n.kind == YamlNode::Kind::list && n.items.size() > kMaxForklifts) {
      error(n.position, std::to_string(n.items.size()) + " forklifts; a scenario holds at most " +
                            std::to_string(kMaxForklifts));
      all_forklifts_placed_ = false;
      return;
    }
    if (n.kind != YamlNode::Kind::list) all_forklifts_placed_ = false;
    read_list(n, [&](const YamlNode& item, std::size_t i) {
      if (!read_forklift(item, i)) all_forklifts_placed_ = false;
    });
  }

  bool read_forklift(const YamlNode& n, std::size_t index) {
    if (!expect_mapping(n, "a forklift")) return false;
    Forklift forklift;
    forklift.position = n.position;
    const Fields f = fields(n, kForkliftKeys, "a forklift");
    const auto id = read_id(f, "forklift", "forklift #" + std::to_string(index + 1));
    const std::string what = label("forklift", id, index);
    std::optional<Cell> start;
    if (const YamlNode* at = f.require("at", what)) start = read_cell(*at, what + " at");
    if (start) {
      const SourcePosition at = f.get("at")->position;
      if (!claim(*start, what, "starts on", at, Ground::floor)) {
        start.reset();
      } else if (auto [it, inserted] = forklift_cells_.try_emplace(index_of(*start), Occupant{what, at});
                 !inserted) {
        error(at, what + " starts on the same cell " + cell_text(*start) + " as " + it->second.label +
                      " (at " + at_text(it->second.position) + ")");
        start.reset();
      }
    }
    bool ok = true;
    if (const YamlNode* heading = f.get("heading")) {
      std::optional<Heading> h;
      if (heading->kind == YamlNode::Kind::scalar) h = parse_heading(heading->text);
      if (h) {
        forklift.heading = *h;
      } else {
        ok = false;
        if (heading->kind != YamlNode::Kind::invalid) {
          error(heading->position,
                "expected a heading (north, east, south or west), found " + describe(*heading) +
                    (heading->kind == YamlNode::Kind::scalar ? kb::did_you_mean(heading->text, kHeadings)
                                                             : std::string()));
        }
      }
    }
    if (!id || !start || !ok) return false;
    forklift.id = *id;
    forklift.start = *start;
    scenario_->forklifts.push_back(std::move(forklift));
    return true;
  }

  // Orders -----------------------------------------------------------------------------------------------

  // The id of a truck or shelf an order names; reports an unknown one with the closest known id.
  template <typename Places>
  std::optional<std::string> read_reference(const YamlNode& n, const std::string& what, std::string_view kind,
                                            const Places& places) {
    auto id = read_identifier(n, std::string(kind) + " id");
    if (!id) return std::nullopt;
    const bool known = std::any_of(places.begin(), places.end(), [&](const auto& p) { return p.id == *id; });
    if (known) return id;
    // A place whose own entry had an error is not in `places`, but its id is known: that error is
    // reported already. The id of another kind of thing is a mistake of its own.
    if (auto owner = ids_.find(*id); owner != ids_.end()) {
      if (owner->second.kind != kind) {
        error(n.position, what + " names '" + *id + "' as its " + std::string(kind) + ", but that is the " +
                              owner->second.kind + " at " + at_text(owner->second.position));
      }
      return std::nullopt;
    }
    std::vector<std::string_view> names;
    if (places.size() <= kb::kMaxSuggestionNames) {
      for (const auto& p : places)
        names.push_back(p.id);
    }
    error(n.position,
          what + " names unknown " + std::string(kind) + " '" + *id + "'" + kb::did_you_mean(*id, names));
    return std::nullopt;
  }

  void read_order(const YamlNode& n, std::size_t index) {
    if (!expect_mapping(n, "an order")) return;
    Order order;
    order.position = n.position;
    const Fields f = fields(n, kOrderKeys, "an order");
    const auto id = read_id(f, "order", "order #" + std::to_string(index + 1));
    const std::string what = label("order", id, index);
    const YamlNode* load = f.get("load");
    const YamlNode* unload = f.get("unload");
    std::optional<std::string> truck;
    if (load != nullptr && unload != nullptr) {
      error(n.position, what + " has both 'load' and 'unload': an order does one of them");
    } else if (load == nullptr && unload == nullptr) {
      error(n.position, what + " has neither 'load' nor 'unload': say which truck to load or unload");
    } else {
      order.kind = load != nullptr ? Order::Kind::load : Order::Kind::unload;
      truck = read_reference(load != nullptr ? *load : *unload, what, "truck", scenario_->trucks);
    }
    std::optional<std::string> goods;
    if (const YamlNode* g = f.require("goods", what)) goods = read_identifier(*g, "goods name");
    bool ok = true;
    if (const YamlNode* shelf = f.get("shelf")) {
      if (load != nullptr && unload == nullptr) {
        error(f.key_node("shelf")->position,
              "'shelf' applies to unload orders only: a load order takes the goods from any shelf holding "
              "them");
        ok = false;
      } else if (auto s = read_reference(*shelf, what, "shelf", scenario_->shelves)) {
        order.shelf = *s;
      } else {
        ok = false;
      }
    }
    if (const YamlNode* release = f.get("release")) {
      auto r = read_number(*release, "release", 0, kMaxSeconds);
      ok = ok && r.has_value();
      if (r) order.release = *r;
    }
    if (!id || !truck || !goods || !ok) return;
    order.id = *id;
    order.truck = *truck;
    order.goods = *goods;
    scenario_->orders.push_back(std::move(order));
  }

  // Faults ------------------------------------------------------------------------------------------------

  void read_faults(const YamlNode& n) {
    if (n.kind == YamlNode::Kind::list && n.items.size() > kMaxFaults) {
      error(n.position, std::to_string(n.items.size()) + " faults; a scenario holds at most " +
                            std::to_string(kMaxFaults));
      return;
    }
    read_list(n, [&](const YamlNode& item, std::size_t i) { read_fault(item, i); });
  }

  // The keys besides the kind's own that each kind takes (kFaultKinds order), and which of them it needs.
  struct FaultShape {
    std::array<std::string_view, 3> keys;
    std::size_t count;
  };
  static constexpr std::array<FaultShape, 7> kFaultShapes{{
      {{"at"}, 1},                         // crash
      {{"wheel", "at"}, 2},                // wheel_stops
      {{"sensor", "at"}, 2},               // sensor_dead
      {{"sensor", "amplitude", "at"}, 3},  // sensor_noise
      {{"from", "until"}, 0},              // drop_messages: both optional
      {{}, 0},                             // delay_messages
      {{"at"}, 1},                         // truck_leaves
  }};

  // Why a key does not belong to a kind of fault, where a reader may have meant something else.
  static std::string misplaced_hint(std::string_view key, Fault::Kind kind) {
    if (key == "at" && kind == Fault::Kind::message_drop)
      return ": messages are dropped from 'from' until 'until' (default: the whole run)";
    if (key == "at" && kind == Fault::Kind::message_delay) return ": messages are delayed for the whole run";
    return {};
  }

  // The forklift a fault names, or nothing after reporting an unknown one.
  std::optional<std::size_t> read_fault_robot(const YamlNode& n, const std::string& what) {
    const auto id = read_reference(n, what, "forklift", scenario_->forklifts);
    if (!id) return std::nullopt;
    const auto& all = scenario_->forklifts;
    return static_cast<std::size_t>(
        std::find_if(all.begin(), all.end(), [&](const Forklift& f) { return f.id == *id; }) - all.begin());
  }

  std::optional<Wheel> read_wheel(const YamlNode& n) {
    if (n.kind == YamlNode::Kind::invalid) return std::nullopt;
    if (n.kind == YamlNode::Kind::scalar && n.text == "left") return Wheel::left;
    if (n.kind == YamlNode::Kind::scalar && n.text == "right") return Wheel::right;
    error(n.position,
          "expected a wheel (left or right), found " + describe(n) +
              (n.kind == YamlNode::Kind::scalar ? kb::did_you_mean(n.text, kWheels) : std::string()));
    return std::nullopt;
  }

  // Reports a fault that repeats an earlier one on the same thing; true when `key` is new.
  bool first_fault(const std::string& key, SourcePosition position, const std::string& message) {
    auto [it, inserted] = fault_targets_.try_emplace(key, position);
    if (!inserted) error(position, message + " (first at " + at_text(it->second) + ")");
    return inserted;
  }

  void read_fault(const YamlNode& n, std::size_t index) {
    if (!expect_mapping(n, "a fault")) return;
    const Fields f = fields(n, kFaultKeys, "a fault");
    std::vector<std::size_t> kinds;
    for (std::size_t k = 0; k < kFaultKinds.size(); ++k) {
      if (f.get(kFaultKinds[k]) != nullptr) kinds.push_back(k);
    }
    const std::string number = "fault #" + std::to_string(index + 1);
    if (kinds.empty()) {
      error(n.position, number +
                            " says not what fails: give one of 'crash', 'wheel_stops', 'sensor_dead', "
                            "'sensor_noise', 'drop_messages', 'delay_messages' and 'truck_leaves'");
      return;
    }
    if (kinds.size() > 1) {
      error(f.key_node(kFaultKinds[kinds[1]])->position,
            number + " has both '" + std::string(kFaultKinds[kinds[0]]) + "' and '" +
                std::string(kFaultKinds[kinds[1]]) + "': write one fault per entry");
      return;
    }
    const std::size_t k = kinds.front();
    const std::string_view kind_key = kFaultKinds[k];
    const std::string what = number + " (" + std::string(kind_key) + ")";
    Fault fault;
    fault.kind = static_cast<Fault::Kind>(k);
    fault.position = n.position;
    const FaultShape& shape = kFaultShapes[k];
    bool ok = true;
    for (std::size_t key = kFaultKinds.size(); key < kFaultKeys.size(); ++key) {
      const std::string_view name = kFaultKeys[key];
      if (f.get(name) == nullptr) continue;
      if (ok_to_read(shape, name)) continue;
      error(f.key_node(name)->position, "'" + std::string(name) + "' does not apply to a '" +
                                            std::string(kind_key) + "' fault" +
                                            misplaced_hint(name, fault.kind));
      ok = false;
    }
    for (std::size_t key = 0; key < shape.count; ++key) {
      if (f.require(shape.keys[key], what) == nullptr) ok = false;
    }
    const YamlNode& value = *f.get(kind_key);
    switch (fault.kind) {
      case Fault::Kind::crash:
      case Fault::Kind::wheel_stops:
      case Fault::Kind::sensor_dead:
      case Fault::Kind::sensor_noise:
        if (auto robot = read_fault_robot(value, what)) {
          fault.robot_index = *robot;
          fault.robot = scenario_->forklifts[*robot].id;
        } else {
          ok = false;
        }
        break;
      case Fault::Kind::truck_leaves:
        if (auto truck = read_reference(value, what, "truck", scenario_->trucks)) {
          const auto& all = scenario_->trucks;
          fault.truck_index = static_cast<std::size_t>(
              std::find_if(all.begin(), all.end(), [&](const Truck& t) { return t.id == *truck; }) -
              all.begin());
          fault.truck = *truck;
        } else {
          ok = false;
        }
        break;
      case Fault::Kind::message_drop:
        if (auto p = read_number(value, "drop_messages", 0, 1)) {
          fault.probability = *p;
        } else {
          ok = false;
        }
        break;
      case Fault::Kind::message_delay:
        if (auto d = read_number(value, "delay_messages", 0, kMaxMessageDelay)) {
          fault.delay = *d;
        } else {
          ok = false;
        }
        break;
    }
    auto read_key = [&](std::string_view key, auto read) {
      if (f.get(key) == nullptr || !ok_to_read(shape, key)) return;
      if (!read(*f.get(key))) ok = false;
    };
    read_key("at", [&](const YamlNode& v) {
      auto t = read_number(v, "at", 0, kMaxFaultTime);
      if (t) fault.at = *t;
      return t.has_value();
    });
    read_key("wheel", [&](const YamlNode& v) {
      auto w = read_wheel(v);
      if (w) fault.wheel = *w;
      return w.has_value();
    });
    read_key("sensor", [&](const YamlNode& v) {
      auto i = read_integer(v, "sensor", 0, kFaultSensorCount - 1);
      if (i) fault.sensor = static_cast<int>(*i);
      return i.has_value();
    });
    read_key("amplitude", [&](const YamlNode& v) {
      auto a = read_integer(v, "amplitude", 1, kMaxNoiseAmplitude);
      if (a) fault.amplitude = static_cast<int>(*a);
      return a.has_value();
    });
    bool window = true;
    read_key("from", [&](const YamlNode& v) {
      auto t = read_number(v, "from", 0, kMaxFaultTime);
      if (t) fault.from = *t;
      window = window && t.has_value();
      return t.has_value();
    });
    read_key("until", [&](const YamlNode& v) {
      auto t = read_number(v, "until", 0, kMaxFaultTime);
      if (t) fault.until = *t;
      window = window && t.has_value();
      return t.has_value();
    });
    if (window && fault.until && *fault.until <= fault.from) {
      error(f.get("until")->position, "'until' (" + number_text(*fault.until) +
                                          ") must be later than 'from' (" + number_text(fault.from) + ")");
      ok = false;
    }
    if (!ok) return;
    const std::string robot = "forklift '" + fault.robot + "'";
    const std::string sensor = "sensor " + std::to_string(fault.sensor) + " of " + robot;
    switch (fault.kind) {
      case Fault::Kind::crash:
        ok = first_fault("crash " + fault.robot, n.position, robot + " crashes twice");
        break;
      case Fault::Kind::wheel_stops:
        ok =
            first_fault("wheel " + fault.robot + " " + std::string(to_string(fault.wheel)), n.position,
                        "the " + std::string(to_string(fault.wheel)) + " wheel of " + robot + " stops twice");
        break;
      case Fault::Kind::sensor_dead:
        ok = first_fault("dead " + fault.robot + " " + std::to_string(fault.sensor), n.position,
                         sensor + " dies twice");
        break;
      case Fault::Kind::sensor_noise:
        ok = first_fault("noise " + fault.robot + " " + std::to_string(fault.sensor), n.position,
                         sensor + " gets noise twice");
        break;
      case Fault::Kind::truck_leaves:
        ok = first_fault("truck " + fault.truck, n.position, "truck '" + fault.truck + "' leaves twice");
        break;
      case Fault::Kind::message_delay:
        ok = first_fault("delay", n.position, "a second 'delay_messages': messages have one delay");
        break;
      case Fault::Kind::message_drop:
        break;  // drops in overlapping windows combine
    }
    if (ok) scenario_->faults.push_back(std::move(fault));
  }

  static bool ok_to_read(const FaultShape& shape, std::string_view key) {
    return std::find(shape.keys.begin(), shape.keys.end(), key) != shape.keys.end();
  }

  // Whole-dock checks -------------------------------------------------------------------------------------

  // A guiding line runs over floor only. Lines are checked row by row and column by column: for each
  // row or column with a line, one pass finds the next obstacle from every cell, so the cost stays one
  // pass over the dock however many and however long the lines are.
  void check_lines() {
    if (!dock_known_ || scenario_->lines.empty()) return;
    const int width = scenario_->width, height = scenario_->height;
    std::vector<std::size_t> order(scenario_->lines.size());
    for (std::size_t i = 0; i < order.size(); ++i)
      order[i] = i;
    // Horizontal lines by row, then vertical ones by column.
    auto key = [&](std::size_t i) {
      const GuidingLine& l = scenario_->lines[i];
      return l.from.y == l.to.y ? std::pair{0, l.from.y} : std::pair{1, l.from.x};
    };
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return key(a) < key(b); });
    std::vector<int> next_obstacle;
    std::pair<int, int> current{-1, -1};
    for (std::size_t i : order) {
      const GuidingLine& l = scenario_->lines[i];
      const bool horizontal = l.from.y == l.to.y;
      if (key(i) != current) {
        current = key(i);
        const int length = horizontal ? width : height;
        next_obstacle.assign(static_cast<std::size_t>(length) + 1, length);
        for (int k = length - 1; k >= 0; --k) {
          const Cell c = horizontal ? Cell{k, l.from.y} : Cell{l.from.x, k};
          next_obstacle[static_cast<std::size_t>(k)] =
              ground_[index_of(c)] != Ground::floor ? k : next_obstacle[static_cast<std::size_t>(k) + 1];
        }
      }
      const int low = horizontal ? std::min(l.from.x, l.to.x) : std::min(l.from.y, l.to.y);
      const int high = horizontal ? std::max(l.from.x, l.to.x) : std::max(l.from.y, l.to.y);
      const int k = next_obstacle[static_cast<std::size_t>(low)];
      if (k > high) continue;
      const Cell c = horizontal ? Cell{k, l.from.y} : Cell{l.from.x, k};
      const Ground g = ground_[index_of(c)];
      std::string message = "guiding line from " + cell_text(l.from) + " to " + cell_text(l.to) + " crosses ";
      if (g == Ground::wall) {
        message += "a wall at " + cell_text(c);
      } else {
        message += (g == Ground::truck ? "the bay of " : "") + occupants_.at(index_of(c)).label + " at " +
                   cell_text(c);
      }
      error(l.position, message);
    }
  }

  // Every shelf and bay needs a floor cell next to it that a forklift can drive to from its start: a
  // breadth-first search over floor cells from all starts. Skipped when a forklift could not be placed,
  // since its absence would make places look unreachable that are not.
  void check_reachability() {
    if (!dock_known_ || !all_forklifts_placed_ || scenario_->forklifts.empty()) return;
    std::vector<std::uint8_t> reached(ground_.size(), 0);
    std::vector<std::uint32_t> queue;  // cell indices; a dock has fewer than 2^32 cells
    for (const Forklift& f : scenario_->forklifts) {
      if (!reached[index_of(f.start)]) {
        reached[index_of(f.start)] = 1;
        queue.push_back(static_cast<std::uint32_t>(index_of(f.start)));
      }
    }
    constexpr std::array<Heading, 4> kAll{Heading::north, Heading::east, Heading::south, Heading::west};
    const auto w = static_cast<std::uint32_t>(scenario_->width);
    auto visit = [&](std::uint32_t i) {
      if (reached[i] || ground_[i] != Ground::floor) return;
      reached[i] = 1;
      queue.push_back(i);
    };
    for (std::size_t head = 0; head < queue.size(); ++head) {
      const std::uint32_t i = queue[head];
      const std::uint32_t x = i % w;
      if (x > 0) visit(i - 1);
      if (x + 1 < w) visit(i + 1);
      if (i >= w) visit(i - w);
      if (i + w < ground_.size()) visit(i + w);
    }
    auto reachable = [&](Cell place) {
      return std::any_of(kAll.begin(), kAll.end(), [&](Heading h) {
        const Cell c = step(place, h);
        return scenario_->inside(c) && reached[index_of(c)];
      });
    };
    for (const Shelf& s : scenario_->shelves) {
      if (!reachable(s.cell))
        error(s.position, "shelf '" + s.id + "' at " + cell_text(s.cell) +
                              " cannot be reached: no forklift can drive to a floor cell next to it");
    }
    for (const Truck& t : scenario_->trucks) {
      if (!reachable(t.bay))
        error(t.position, "the bay " + cell_text(t.bay) + " of truck '" + t.id +
                              "' cannot be reached: no forklift can drive to a floor cell next to it");
    }
  }

  ErrorList& errors_;
  Scenario* scenario_ = nullptr;
  bool dock_known_ = false;
  bool all_forklifts_placed_ = true;
  std::vector<Ground> ground_;
  std::unordered_map<std::size_t, Occupant> occupants_;       ///< shelves and trucks by cell index
  std::unordered_map<std::size_t, Occupant> forklift_cells_;  ///< forklift starts by cell index
  struct Owner {
    std::string kind;  ///< "shelf", "truck", "forklift" or "order"
    SourcePosition position;
  };
  std::unordered_map<std::string, Owner> ids_;
  std::unordered_map<std::string, SourcePosition> fault_targets_;  ///< what a fault hit, for duplicates
};

std::string stem_of(const std::string& file) {
  const std::string stem = std::filesystem::path(file).stem().string();
  return stem.empty() ? std::string("scenario") : stem;
}

}  // namespace

std::optional<Scenario> parse_scenario(std::string_view text, const std::string& file,
                                       kb::Diagnostics& diagnostics) {
  ErrorList errors;
  Scenario scenario;
  scenario.file = file;
  scenario.name = stem_of(file);

  if (text.size() > kMaxScenarioBytes) {
    errors.add({1, 1}, "the file is larger than " + std::to_string(kMaxScenarioBytes) +
                           " bytes, the most a scenario may have");
  } else if (auto bad = check_text(text)) {
    errors.add(bad->first, std::move(bad->second));
  } else {
    const YamlTree tree = read_yaml_tree(text, [&](SourcePosition position, std::string message) {
      errors.add(position, std::move(message));
    });
    // A file with a YAML syntax error is reported for that error alone: its tree is cut short, and
    // messages about what is missing from it would be wrong.
    if (tree.complete && !tree.root) {
      errors.add({1, 1}, "the file is empty: a scenario needs at least the keys 'dock' and 'forklifts'");
    } else if (tree.complete) {
      ScenarioReader(errors).read(*tree.root, scenario);
    }
  }

  if (errors.empty()) return scenario;
  errors.report(file, diagnostics);
  return std::nullopt;
}

std::optional<Scenario> load_scenario(const std::string& path, kb::Diagnostics& diagnostics) {
  const std::optional<std::string> text =
      kb::read_input_file(path, diagnostics, kMaxScenarioBytes, "a scenario");
  if (!text) return std::nullopt;
  return parse_scenario(*text, path, diagnostics);
}

}  // namespace interrap::domains
