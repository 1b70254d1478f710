#include "warehouse/lacam_result.h"

#include <charconv>
#include <cstdio>

#include "kb/input_file.h"

namespace interrap::warehouse {
namespace {

void write_cells(std::string& out, const std::vector<Cell>& cells) {
  for (const Cell c : cells) {
    out += '(';
    out += std::to_string(c.x);
    out += ',';
    out += std::to_string(c.y);
    out += "),";
  }
}

std::string format_ms(double ms) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.3f", ms);
  std::string s = buffer;
  while (s.find('.') != std::string::npos && (s.back() == '0' || s.back() == '.')) {
    const bool dot = s.back() == '.';
    s.pop_back();
    if (dot) break;
  }
  return s;
}

template <typename T>
bool parse_number(std::string_view s, T& out) {
  if (s.empty()) return false;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && ptr == s.data() + s.size();
}

/// The cells of `(x,y),(x,y),...` from `s`, whose first character is at `column`; nothing, with an error,
/// else.
std::optional<std::vector<Cell>> parse_cells(std::string_view s, const std::string& file, std::uint32_t line,
                                             std::uint32_t column, kb::Diagnostics& diagnostics) {
  std::vector<Cell> cells;
  std::size_t i = 0;
  const auto fail = [&](std::string expected) {
    const std::string found =
        i < s.size() ? std::string("'") + s[i] + "'" : std::string("the end of the line");
    diagnostics.error(file, {line, static_cast<std::uint32_t>(column + i)},
                      "expected " + expected + ", found " + found);
    return std::nullopt;
  };
  const auto number = [&](int& out) {
    std::size_t j = i;
    if (j < s.size() && s[j] == '-') ++j;
    while (j < s.size() && s[j] >= '0' && s[j] <= '9')
      ++j;
    if (!parse_number(s.substr(i, j - i), out)) return false;
    i = j;
    return true;
  };
  while (i < s.size() && s[i] != '\r') {
    Cell c;
    if (s[i] != '(') return fail("'('");
    ++i;
    if (!number(c.x)) return fail("an integer x");
    if (i >= s.size() || s[i] != ',') return fail("','");
    ++i;
    if (!number(c.y)) return fail("an integer y");
    if (i >= s.size() || s[i] != ')') return fail("')'");
    ++i;
    cells.push_back(c);
    // LaCAM3 puts a comma after every cell, the last one too; a missing last one is accepted.
    if (i < s.size() && s[i] == ',') {
      ++i;
    } else if (i < s.size()) {
      return fail("','");
    }
  }
  return cells;
}

}  // namespace

LacamResult make_lacam_result(const std::string& map_path, const std::string& solver,
                              const std::vector<Cell>& starts, const std::vector<Cell>& goals,
                              const Plan& plan, const Validation& validation, double comp_time_ms) {
  LacamResult r;
  r.agents = static_cast<int>(starts.size());
  const std::size_t slash = map_path.find_last_of('/');
  r.map_file = slash == std::string::npos ? map_path : map_path.substr(slash + 1);
  r.solver = solver;
  r.solved = !plan.empty() && validation.valid();
  r.soc = validation.sum_of_costs;
  r.soc_lb = validation.sum_of_costs_lb;
  r.makespan = validation.makespan;
  r.makespan_lb = validation.makespan_lb;
  r.comp_time_ms = comp_time_ms;
  r.starts = starts;
  r.goals = goals;
  r.solution = plan;
  return r;
}

std::string format_lacam_result(const LacamResult& r) {
  std::string out;
  out += "agents=" + std::to_string(r.agents) + "\n";
  out += "map_file=" + r.map_file + "\n";
  out += "solver=" + r.solver + "\n";
  out += std::string("solved=") + (r.solved ? "1" : "0") + "\n";
  out += "soc=" + std::to_string(r.soc) + "\n";
  out += "soc_lb=" + std::to_string(r.soc_lb) + "\n";
  out += "makespan=" + std::to_string(r.makespan) + "\n";
  out += "makespan_lb=" + std::to_string(r.makespan_lb) + "\n";
  out += "comp_time=" + format_ms(r.comp_time_ms) + "\n";
  for (const auto& [key, value] : r.extra)
    out += key + "=" + value + "\n";
  if (!r.starts.empty()) {
    out += "starts=";
    write_cells(out, r.starts);
    out += "\n";
  }
  if (!r.goals.empty()) {
    out += "goals=";
    write_cells(out, r.goals);
    out += "\n";
  }
  out += "solution=\n";
  for (std::size_t t = 0; t < r.solution.size(); ++t) {
    out += std::to_string(t) + ":";
    write_cells(out, r.solution[t]);
    out += "\n";
  }
  return out;
}

std::optional<LacamResult> parse_lacam_result(std::string_view text, const std::string& file,
                                              kb::Diagnostics& diagnostics) {
  const std::size_t errors_before = diagnostics.error_count();
  LacamResult r;
  bool in_solution = false;
  bool seen_agents = false;
  long last_t = -1;
  std::uint32_t number = 0;
  std::size_t begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(begin, end - begin);
    begin = end + 1;
    ++number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.empty()) continue;
    if (in_solution) {
      const std::size_t colon = line.find(':');
      long t = -1;
      if (colon == std::string_view::npos || !parse_number(line.substr(0, colon), t)) {
        diagnostics.error(
            file, {number, 1},
            "expected 't:(x,y),...' in the solution, found '" + std::string(line.substr(0, 40)) + "'");
        continue;
      }
      if (t != last_t + 1) {
        diagnostics.error(
            file, {number, 1},
            "expected time step " + std::to_string(last_t + 1) + ", found " + std::to_string(t));
      }
      last_t = t;
      std::optional<std::vector<Cell>> cells = parse_cells(
          line.substr(colon + 1), file, number, static_cast<std::uint32_t>(colon + 2), diagnostics);
      if (!cells) continue;
      // Without an agents= line, the first time step gives the number of agents.
      if (!seen_agents && r.solution.empty()) {
        r.agents = static_cast<int>(cells->size());
        seen_agents = true;
      }
      if (cells->size() != static_cast<std::size_t>(r.agents)) {
        diagnostics.error(file, {number, static_cast<std::uint32_t>(colon + 2)},
                          "expected " + std::to_string(r.agents) + " cells (one per agent), found " +
                              std::to_string(cells->size()));
      }
      r.solution.push_back(std::move(*cells));
      continue;
    }
    const std::size_t eq = line.find('=');
    if (eq == std::string_view::npos) continue;  // LaCAM3's free-form planner message
    const std::string key(line.substr(0, eq));
    const std::string_view value = line.substr(eq + 1);
    const std::uint32_t value_column = static_cast<std::uint32_t>(eq + 2);
    const auto bad = [&](const char* expected) {
      diagnostics.error(file, {number, value_column},
                        "expected " + std::string(expected) + " for " + key + ", found '" +
                            std::string(value.substr(0, 40)) + "'");
    };
    if (key == "solution") {
      in_solution = true;
    } else if (key == "agents") {
      if (!parse_number(value, r.agents) || r.agents < 0) bad("a non-negative integer");
      seen_agents = true;
    } else if (key == "map_file") {
      r.map_file = std::string(value);
    } else if (key == "solver") {
      r.solver = std::string(value);
    } else if (key == "solved") {
      if (value == "1" || value == "0") {
        r.solved = value == "1";
      } else {
        bad("0 or 1");
      }
    } else if (key == "soc" || key == "soc_lb" || key == "makespan" || key == "makespan_lb") {
      long& target = key == "soc"        ? r.soc
                     : key == "soc_lb"   ? r.soc_lb
                     : key == "makespan" ? r.makespan
                                         : r.makespan_lb;
      if (!parse_number(value, target)) bad("an integer");
    } else if (key == "comp_time") {
      if (!parse_number(value, r.comp_time_ms)) bad("a number of milliseconds");
    } else if (key == "starts" || key == "goals") {
      if (auto cells = parse_cells(value, file, number, value_column, diagnostics)) {
        if (seen_agents && cells->size() != static_cast<std::size_t>(r.agents)) {
          diagnostics.error(file, {number, value_column},
                            "expected " + std::to_string(r.agents) + " cells (one per agent), found " +
                                std::to_string(cells->size()));
        }
        (key == "starts" ? r.starts : r.goals) = std::move(*cells);
      }
    } else {
      r.extra.emplace_back(key, std::string(value));
    }
  }
  if (!in_solution && diagnostics.error_count() == errors_before) {
    diagnostics.error(file, {number + 1, 1}, "expected a 'solution=' line, found the end of the file");
  }
  if (diagnostics.error_count() != errors_before) return std::nullopt;
  return r;
}

std::optional<LacamResult> load_lacam_result(const std::string& path, kb::Diagnostics& diagnostics) {
  // A result of 1,000 agents over 1,000 steps is about 10 MB; allow for far more.
  const std::optional<std::string> text =
      kb::read_input_file(path, diagnostics, std::size_t{256} << 20, "a result file");
  if (!text) return std::nullopt;
  return parse_lacam_result(*text, path, diagnostics);
}

}  // namespace interrap::warehouse
