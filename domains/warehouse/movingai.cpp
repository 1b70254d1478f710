#include "warehouse/movingai.h"

#include <charconv>
#include <cstdlib>
#include <map>
#include <utility>

#include "kb/input_file.h"

namespace interrap::warehouse {
namespace {

struct Line {
  std::string_view text;  // without the line break (and a '\r' before it)
  std::uint32_t number = 0;
};

std::vector<Line> split_lines(std::string_view text) {
  std::vector<Line> lines;
  std::uint32_t number = 1;
  std::size_t begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find('\n', begin);
    const std::size_t next = end == std::string_view::npos ? text.size() : end + 1;
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(begin, end - begin);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back({line, number++});
    begin = next;
  }
  return lines;
}

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

bool blank(std::string_view s) {
  for (char c : s)
    if (!is_space(c)) return false;
  return true;
}

struct Field {
  std::string_view text;
  std::uint32_t column = 0;
};

std::vector<Field> split_fields(std::string_view line) {
  std::vector<Field> fields;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i]))
      ++i;
    if (i == line.size()) break;
    const std::size_t start = i;
    while (i < line.size() && !is_space(line[i]))
      ++i;
    fields.push_back({line.substr(start, i - start), static_cast<std::uint32_t>(start + 1)});
  }
  return fields;
}

/// `text` shortened for a message.
std::string shown(std::string_view text) {
  constexpr std::size_t kMax = 40;
  if (text.size() <= kMax) return std::string(text);
  return std::string(text.substr(0, kMax)) + "...";
}

/// The character as a message shows it: printable ones quoted, others as a code.
std::string shown_char(char c) {
  const auto u = static_cast<unsigned char>(c);
  if (u >= 0x21 && u < 0x7f) return std::string("'") + c + "'";
  static const char* hex = "0123456789abcdef";
  return std::string("byte 0x") + hex[u >> 4] + hex[u & 15];
}

std::optional<int> parse_int(std::string_view s) {
  int value = 0;
  const char* first = s.data();
  const char* last = s.data() + s.size();
  if (first != last && *first == '+') ++first;
  const auto [ptr, ec] = std::from_chars(first, last, value);
  if (ec != std::errc() || ptr != last || first == last) return std::nullopt;
  return value;
}

std::optional<double> parse_double(std::string_view s) {
  // std::from_chars for double is in GCC 12's libstdc++; strtod would accept "inf" and hex too.
  double value = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec != std::errc() || ptr != s.data() + s.size() || s.empty()) return std::nullopt;
  if (!(value >= 0) || value > 1e12) return std::nullopt;
  return value;
}

int cell_kind(char c) {  // 0 free, 1 blocked, -1 unknown
  switch (c) {
    case '.':
    case 'G':
      return 0;
    case '@':
    case 'O':
    case 'T':
    case 'S':
    case 'W':
      return 1;
    default:
      return -1;
  }
}

kb::SourcePosition at(std::uint32_t line, std::uint32_t column) {
  return {line, column};
}

}  // namespace

std::optional<GridMap> parse_map(std::string_view text, const std::string& file,
                                 kb::Diagnostics& diagnostics) {
  const std::size_t errors_before = diagnostics.error_count();
  const std::vector<Line> lines = split_lines(text);
  std::size_t i = 0;
  const auto skip_blank = [&] {
    while (i < lines.size() && blank(lines[i].text))
      ++i;
  };
  const auto end_position = [&] {
    if (lines.empty()) return at(1, 1);
    if (text.ends_with('\n')) return at(lines.back().number + 1, 1);
    return at(lines.back().number, static_cast<std::uint32_t>(lines.back().text.size() + 1));
  };

  // The header: `type octile`, then `height H` and `width W` (either order), then `map`.
  int height = -1;
  int width = -1;
  bool header_ok = true;
  skip_blank();
  if (i == lines.size()) {
    diagnostics.error(file, at(1, 1), "expected 'type octile', found an empty file");
    return std::nullopt;
  }
  {
    const std::vector<Field> f = split_fields(lines[i].text);
    if (f.size() != 2 || f[0].text != "type" || f[1].text != "octile") {
      diagnostics.error(file, at(lines[i].number, f.empty() ? 1 : f[0].column),
                        "expected 'type octile', found '" + shown(lines[i].text) + "'");
      header_ok = false;
    }
    if (!f.empty() && f[0].text == "type") ++i;  // else the line may be the height or width: read it as such
  }
  while (i < lines.size()) {
    skip_blank();
    if (i == lines.size()) break;
    const std::vector<Field> f = split_fields(lines[i].text);
    if (f[0].text == "map" && f.size() == 1) break;
    if (f[0].text == "height" || f[0].text == "width") {
      int& target = f[0].text == "height" ? height : width;
      const std::string name(f[0].text);
      if (f.size() != 2) {
        diagnostics.error(file, at(lines[i].number, f[0].column),
                          "expected '" + name + " N', found '" + shown(lines[i].text) + "'");
        header_ok = false;
      } else if (target != -1) {
        diagnostics.error(file, at(lines[i].number, f[0].column),
                          "expected one '" + name + "' line, found a second");
        header_ok = false;
      } else {
        const std::optional<int> value = parse_int(f[1].text);
        if (!value || *value < 1 || *value > kMaxMapSide) {
          diagnostics.error(file, at(lines[i].number, f[1].column),
                            "expected the " + name + " as a whole number from 1 to " +
                                std::to_string(kMaxMapSide) + ", found '" + shown(f[1].text) + "'");
          header_ok = false;
          target = 0;
        } else {
          target = *value;
        }
      }
      ++i;
      continue;
    }
    diagnostics.error(file, at(lines[i].number, f[0].column),
                      "expected 'height', 'width' or 'map', found '" + shown(lines[i].text) + "'");
    return std::nullopt;  // past a line we do not understand, the rows cannot be told from the header
  }
  if (i == lines.size()) {
    diagnostics.error(file, end_position(), "expected the 'map' line, found the end of the file");
    return std::nullopt;
  }
  const std::uint32_t map_line = lines[i].number;
  if (height == -1) {
    diagnostics.error(file, at(map_line, 1), "expected a 'height' line before 'map', found none");
    header_ok = false;
  }
  if (width == -1) {
    diagnostics.error(file, at(map_line, 1), "expected a 'width' line before 'map', found none");
    header_ok = false;
  }
  ++i;
  if (!header_ok || height <= 0 || width <= 0) return std::nullopt;

  GridMap map;
  map.width = width;
  map.height = height;
  // A row takes at least `width` bytes: a header promising more cells than the text holds gets its
  // missing-row errors without the memory of the grid it promises.
  const bool store = static_cast<std::size_t>(width) * height <= text.size();
  if (store) map.blocked.assign(static_cast<std::size_t>(width) * height, 1);
  int row = 0;
  for (; i < lines.size() && row < height; ++i, ++row) {
    const std::string_view cells = lines[i].text;
    const std::size_t n = std::min<std::size_t>(cells.size(), width);
    for (std::size_t x = 0; x < n; ++x) {
      const int kind = cell_kind(cells[x]);
      if (kind < 0) {
        diagnostics.error(
            file, at(lines[i].number, static_cast<std::uint32_t>(x + 1)),
            "expected a cell ('.', 'G', '@', 'O', 'T', 'S' or 'W'), found " + shown_char(cells[x]));
      } else {
        if (store) map.blocked[map.index(static_cast<int>(x), row)] = static_cast<std::uint8_t>(kind);
      }
    }
    if (cells.size() != static_cast<std::size_t>(width)) {
      diagnostics.error(file, at(lines[i].number, static_cast<std::uint32_t>(n + 1)),
                        "expected " + std::to_string(width) + " cells in the row of y=" +
                            std::to_string(row) + ", found " + std::to_string(cells.size()));
    }
  }
  if (row < height) {
    diagnostics.error(
        file, end_position(),
        "expected " + std::to_string(height) + " rows after 'map', found " + std::to_string(row));
  }
  // Blank lines at the end are tolerated; anything else is an extra row.
  std::size_t extra = 0;
  std::uint32_t first_extra = 0;
  for (; i < lines.size(); ++i) {
    if (blank(lines[i].text)) continue;
    if (extra++ == 0) first_extra = lines[i].number;
  }
  if (extra != 0) {
    diagnostics.error(
        file, at(first_extra, 1),
        "expected " + std::to_string(height) + " rows after 'map', found " + std::to_string(height + extra));
  }
  if (diagnostics.error_count() != errors_before) return std::nullopt;
  return map;
}

std::optional<GridMap> load_map(const std::string& path, kb::Diagnostics& diagnostics) {
  const std::optional<std::string> text =
      kb::read_input_file(path, diagnostics, kb::kMaxInputFileBytes, "a map");
  if (!text) return std::nullopt;
  return parse_map(*text, path, diagnostics);
}

std::optional<Scenario> parse_scen(std::string_view text, const std::string& file,
                                   kb::Diagnostics& diagnostics) {
  static constexpr std::array<const char*, kScenFields> kNames = {
      "bucket", "map", "width", "height", "start_x", "start_y", "goal_x", "goal_y", "optimal_length"};
  const std::size_t errors_before = diagnostics.error_count();
  Scenario scenario;
  scenario.file = file;
  bool first = true;
  for (const Line& line : split_lines(text)) {
    if (blank(line.text)) continue;
    const std::vector<Field> f = split_fields(line.text);
    if (first) {
      first = false;
      if (f[0].text == "version") {
        const std::optional<double> version = f.size() == 2 ? parse_double(f[1].text) : std::nullopt;
        if (!version) {
          diagnostics.error(file, at(line.number, f[0].column),
                            "expected 'version N', found '" + shown(line.text) + "'");
        } else {
          scenario.version = static_cast<int>(*version);
        }
        continue;
      }
    }
    if (f.size() != kScenFields) {
      diagnostics.error(file, at(line.number, f[0].column),
                        "expected 9 fields (bucket map width height start_x start_y goal_x goal_y "
                        "optimal_length), found " +
                            std::to_string(f.size()));
      continue;
    }
    ScenarioAgent agent;
    agent.position = at(line.number, f[0].column);
    for (std::size_t k = 0; k < kScenFields; ++k)
      agent.fields[k] = at(line.number, f[k].column);
    bool ok = true;
    const auto integer = [&](std::size_t k, int& out) {
      const std::optional<int> value = parse_int(f[k].text);
      if (!value) {
        diagnostics.error(
            file, agent.fields[k],
            std::string("expected an integer for ") + kNames[k] + ", found '" + shown(f[k].text) + "'");
        ok = false;
        return;
      }
      out = *value;
    };
    integer(0, agent.bucket);
    agent.map = std::string(f[1].text);
    integer(2, agent.map_width);
    integer(3, agent.map_height);
    integer(4, agent.start_x);
    integer(5, agent.start_y);
    integer(6, agent.goal_x);
    integer(7, agent.goal_y);
    if (const std::optional<double> optimal = parse_double(f[8].text)) {
      agent.optimal = *optimal;
    } else {
      diagnostics.error(
          file, agent.fields[8],
          "expected a non-negative number for optimal_length, found '" + shown(f[8].text) + "'");
      ok = false;
    }
    if (ok) scenario.agents.push_back(std::move(agent));
  }
  if (diagnostics.error_count() != errors_before) return std::nullopt;
  return scenario;
}

std::optional<Scenario> load_scen(const std::string& path, kb::Diagnostics& diagnostics) {
  const std::optional<std::string> text =
      kb::read_input_file(path, diagnostics, kb::kMaxInputFileBytes, "a scenario");
  if (!text) return std::nullopt;
  return parse_scen(*text, path, diagnostics);
}

std::optional<std::vector<ScenarioAgent>> select_agents(const Scenario& scenario, const GridMap& map, int n,
                                                        kb::Diagnostics& diagnostics) {
  const std::string& file = scenario.file;
  if (n < 1) {
    diagnostics.error(file, at(1, 1), "expected at least 1 agent, asked for " + std::to_string(n));
    return std::nullopt;
  }
  if (static_cast<std::size_t>(n) > scenario.agents.size()) {
    diagnostics.error(file, at(1, 1),
                      "expected at most " + std::to_string(scenario.agents.size()) +
                          " agents (the rows of the file), asked for " + std::to_string(n));
    return std::nullopt;
  }
  const std::size_t errors_before = diagnostics.error_count();
  std::vector<ScenarioAgent> agents(scenario.agents.begin(), scenario.agents.begin() + n);
  std::map<std::pair<int, int>, std::uint32_t> starts;  // cell -> line of the first agent there
  std::map<std::pair<int, int>, std::uint32_t> goals;
  const std::string map_size = std::to_string(map.width) + " x " + std::to_string(map.height);
  for (const ScenarioAgent& a : agents) {
    if (a.map_width != map.width || a.map_height != map.height) {
      diagnostics.error(file, a.field(ScenField::width),
                        "expected the map size " + map_size + ", found " + std::to_string(a.map_width) +
                            " x " + std::to_string(a.map_height));
    }
    const auto check = [&](const char* what, int x, int y, ScenField field,
                           std::map<std::pair<int, int>, std::uint32_t>& seen) {
      const std::string cell = "(" + std::to_string(x) + ", " + std::to_string(y) + ")";
      if (!map.inside(x, y)) {
        diagnostics.error(file, a.field(field),
                          std::string("expected a ") + what + " inside the map (0 <= x < " +
                              std::to_string(map.width) + ", 0 <= y < " + std::to_string(map.height) +
                              "), found " + cell);
        return;
      }
      if (!map.free(x, y)) {
        diagnostics.error(
            file, a.field(field),
            std::string("expected a ") + what + " on a free cell, found " + cell + ", an obstacle");
        return;
      }
      const auto [it, inserted] = seen.emplace(std::pair{x, y}, a.position.line);
      if (!inserted) {
        diagnostics.error(file, a.field(field),
                          std::string("expected a ") + what + " of its own, found " + cell + ", the " + what +
                              " of the agent on line " + std::to_string(it->second));
      }
    };
    check("start", a.start_x, a.start_y, ScenField::start_x, starts);
    check("goal", a.goal_x, a.goal_y, ScenField::goal_x, goals);
  }
  if (diagnostics.error_count() != errors_before) return std::nullopt;
  return agents;
}

}  // namespace interrap::warehouse
