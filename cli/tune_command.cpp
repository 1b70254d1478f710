// interrap tune [SCENARIO] [--world grid|khepera] [--agents reactive|local|cooperative]
//               [--train-seeds A..B] [--test-seeds C..D] [--budget N] [--algorithm NAME]
//               [--params FILE] [-o OUT.yaml] [--jobs N] [--quiet]
//
// Tunes the parameters of DynamicPrioritySelection (section 4.3: priorities from the degree of
// satisfaction) with NLopt over the training seeds of a scenario, then runs static selection, the
// default parameters and the tuned ones on the held-out test seeds and compares them (docs/cli.md).

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <nlopt.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "cli/commands.h"
#include "cli/paired_comparison.h"
#include "domains/embedded.h"
#include "domains/forks/forks_agent.h"
#include "domains/forks/forks_contractor.h"
#include "domains/forks/forks_cooperation.h"
#include "domains/scenario.h"
#include "domains/simulation.h"
#include "kb/input_file.h"
#include "reactor/pattern_library.h"
#include "reactor/selection.h"

namespace interrap::cli {
namespace {

constexpr const char* kDefaultScenario = "domains/forks/scenarios/crowded.yaml";
// NLopt's seed for the stochastic algorithms (GN_CRS2_LM, GN_ISRES, ...): fixed, so a tuning run is a
// function of its flags.
constexpr unsigned long kNloptSeed = 4243;

struct TuneCommandOptions {
  std::string scenario;
  std::string world = "grid";
  std::string agents = "cooperative";
  std::vector<std::string> faults;
  std::string train_seeds = "1..4";
  std::string test_seeds = "101..108";
  long long budget = 30;
  std::string algorithm = "GN_DIRECT_L";
  std::string params;
  std::string out = "tuned.yaml";
  unsigned jobs = 0;  // 0: one per core, at most one per seed
  bool quiet = false;
};

struct SeedRange {
  std::uint64_t first = 0;
  std::uint64_t last = 0;
  std::size_t size() const { return static_cast<std::size_t>(last - first + 1); }
  std::string text() const { return std::to_string(first) + ".." + std::to_string(last); }
};

// The derivative-free algorithms of NLopt that need nothing but bounds (no local sub-optimizer, no
// gradient). The stochastic ones get kNloptSeed.
constexpr std::array<const char*, 12> kAlgorithms{
    "GN_DIRECT_L", "GN_DIRECT", "GN_DIRECT_L_RAND", "GN_CRS2_LM",      "GN_ISRES",      "GN_ESCH",
    "LN_BOBYQA",   "LN_COBYLA", "LN_SBPLX",         "LN_NEWUOA_BOUND", "LN_NELDERMEAD", "LN_PRAXIS"};

std::string algorithm_list() {
  std::string text;
  for (const char* a : kAlgorithms)
    text += (text.empty() ? "" : ", ") + std::string(a);
  return text;
}

// "A..B" (inclusive) or "A". Nothing, with a message, otherwise.
std::optional<SeedRange> parse_seed_range(const std::string& text, const char* flag, std::string& error) {
  auto number = [](std::string_view s, std::uint64_t& v) {
    if (s.empty()) return false;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    return ec == std::errc() && end == s.data() + s.size();
  };
  const std::size_t dots = text.find("..");
  SeedRange r;
  const bool ok = dots == std::string::npos ? number(text, r.first) && (r.last = r.first, true)
                                            : number(std::string_view(text).substr(0, dots), r.first) &&
                                                  number(std::string_view(text).substr(dots + 2), r.last);
  if (!ok) {
    error =
        std::string(flag) + ": '" + text + "' is not a seed range: write A..B (for example 1..4) or one seed";
    return std::nullopt;
  }
  if (r.last < r.first) {
    error = std::string(flag) + ": '" + text + "' is empty: the first seed is larger than the last";
    return std::nullopt;
  }
  if (r.last - r.first >= 10000) {
    error = std::string(flag) + ": '" + text + "' has more than 10000 seeds";
    return std::nullopt;
  }
  return r;
}

// The shortest text that reads back as the same double.
std::string number_text(double v) {
  char buffer[64];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, v);
  return ec == std::errc() ? std::string(buffer, end) : std::to_string(v);
}

kb::SourcePosition position_of(const YAML::Mark& mark) {
  if (mark.is_null() || mark.line < 0 || mark.column < 0) return {};
  return {static_cast<std::uint32_t>(mark.line) + 1, static_cast<std::uint32_t>(mark.column) + 1};
}

// Reads a parameter file (docs/cli.md: `selection: dynamic` and a `parameters:` mapping of name to
// value; JSON is YAML too) into `selection`. Every error goes to `diagnostics` with file:line:col.
bool read_params(const std::string& path, reactor::DynamicPrioritySelection& selection,
                 kb::Diagnostics& diagnostics, std::vector<std::string>* agents = nullptr) {
  const std::optional<std::string> text = kb::read_input_file(path, diagnostics);
  if (!text) return false;
  YAML::Node root;
  try {
    root = YAML::Load(*text);
  } catch (const YAML::Exception& e) {
    diagnostics.error(path, position_of(e.mark), "malformed YAML: " + e.msg);
    return false;
  }
  if (!root.IsMap()) {
    diagnostics.error(path, position_of(root.Mark()),
                      "a parameter file is a mapping with 'selection: dynamic' and 'parameters:'");
    return false;
  }
  const std::vector<reactor::SelectionParameter> known = selection.parameters();
  std::string known_names;
  for (const auto& p : known)
    known_names += (known_names.empty() ? "" : ", ") + p.name;
  bool have_parameters = false;
  std::set<std::string> seen_keys;
  for (const auto& entry : root) {
    const YAML::Node& key = entry.first;
    const YAML::Node& value = entry.second;
    const std::string name = key.IsScalar() ? key.Scalar() : std::string();
    if (!seen_keys.insert(name).second) {
      diagnostics.error(path, position_of(key.Mark()), "'" + name + "' given twice");
      continue;
    }
    if (name == "selection") {
      if (!value.IsScalar() || value.Scalar() != "dynamic")
        diagnostics.error(path, position_of(value.Mark()),
                          "selection: only 'dynamic' (DynamicPrioritySelection) has parameters");
    } else if (name == "agents") {
      // The agent types the parameters were tuned for: one name or a list of them.
      std::vector<YAML::Node> names;
      if (value.IsScalar()) {
        names.push_back(value);
      } else if (value.IsSequence() && value.size() > 0) {
        for (const auto& n : value)
          names.push_back(n);
      } else {
        diagnostics.error(path, position_of(value.Mark()),
                          "agents: expected reactive, local or cooperative, or a list of them");
        continue;
      }
      for (const YAML::Node& n : names) {
        const std::string a = n.IsScalar() ? n.Scalar() : std::string();
        if (std::find(kAgentTypes.begin(), kAgentTypes.end(), a) == kAgentTypes.end()) {
          diagnostics.error(path, position_of(n.Mark()),
                            "agents: unknown agent type '" + a + "' (reactive, local or cooperative)");
        } else if (agents != nullptr) {
          agents->push_back(a);
        }
      }
    } else if (name == "parameters") {
      have_parameters = true;
      if (!value.IsMap()) {
        diagnostics.error(path, position_of(value.Mark()), "parameters: expected a mapping of name: value");
        continue;
      }
      std::set<std::string> seen;
      for (const auto& p : value) {
        const std::string pname = p.first.IsScalar() ? p.first.Scalar() : std::string();
        const auto it = std::find_if(known.begin(), known.end(),
                                     [&](const reactor::SelectionParameter& k) { return k.name == pname; });
        if (it == known.end()) {
          diagnostics.error(path, position_of(p.first.Mark()),
                            "unknown parameter '" + pname + "' (the parameters: " + known_names + ")");
          continue;
        }
        if (!seen.insert(pname).second) {
          diagnostics.error(path, position_of(p.first.Mark()), "parameter '" + pname + "' given twice");
          continue;
        }
        double v = 0.0;
        const std::string s = p.second.IsScalar() ? p.second.Scalar() : std::string();
        const char* begin = s.data();
        if (!s.empty() && s[0] == '+') ++begin;
        const auto [end, ec] = std::from_chars(begin, s.data() + s.size(), v);
        if (s.empty() || ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v)) {
          diagnostics.error(path, position_of(p.second.Mark()),
                            "parameter '" + pname + "': expected a number, not '" + s + "'");
          continue;
        }
        if (v < it->lower || v > it->upper) {
          diagnostics.error(path, position_of(p.second.Mark()),
                            "parameter '" + pname + "': " + s + " is outside its range [" +
                                number_text(it->lower) + ", " + number_text(it->upper) + "]");
          continue;
        }
        selection.set_parameter(pname, v);
      }
    } else {
      diagnostics.error(
          path, position_of(key.Mark()),
          "unknown key '" + name + "' (a parameter file has 'selection', 'agents' and 'parameters')");
    }
  }
  if (!have_parameters && !diagnostics.has_errors())
    diagnostics.error(path, position_of(root.Mark()), "no 'parameters:' mapping");
  return !diagnostics.has_errors();
}

// The parameter file: YAML, or JSON when the name ends in .json. `comment` lines go into the YAML
// header.
std::string params_text(const std::vector<reactor::SelectionParameter>& params, bool json,
                        const std::string& agents, const std::vector<std::string>& comment) {
  std::string text;
  if (json) {
    text = "{\n  \"selection\": \"dynamic\",\n  \"agents\": \"" + agents + "\",\n  \"parameters\": {\n";
    for (std::size_t i = 0; i < params.size(); ++i)
      text += "    \"" + params[i].name + "\": " + number_text(params[i].value) +
              (i + 1 < params.size() ? ",\n" : "\n");
    return text + "  }\n}\n";
  }
  for (const std::string& line : comment)
    text += "# " + line + "\n";
  text += "selection: dynamic\nagents: " + agents + "\nparameters:\n";
  for (const auto& p : params)
    text += "  " + p.name + ": " + number_text(p.value) + "  # [" + number_text(p.lower) + ", " +
            number_text(p.upper) + "] " + p.description + "\n";
  return text;
}

// --- evaluation ------------------------------------------------------------------------------------

struct SeedResult {
  std::uint64_t seed = 0;
  std::size_t done = 0;
  std::size_t total = 0;
  double order_seconds = 0.0;  // summed over the done orders
  std::uint64_t collisions = 0;
  double mean_order_time() const {
    return done > 0 ? order_seconds / static_cast<double>(done) : std::numeric_limits<double>::quiet_NaN();
  }
};

struct Evaluation {
  std::vector<SeedResult> seeds;
  double mean_done = 0.0;
  double mean_order_time = std::numeric_limits<double>::infinity();  // over every done order
  double mean_collisions = 0.0;
  std::size_t total = 0;  // orders per seed (the first seed's)
};

Evaluation summarise(std::vector<SeedResult> seeds) {
  Evaluation e;
  double done = 0.0, seconds = 0.0, collisions = 0.0;
  for (const SeedResult& s : seeds) {
    done += static_cast<double>(s.done);
    seconds += s.order_seconds;
    collisions += static_cast<double>(s.collisions);
  }
  const double n = static_cast<double>(seeds.size());
  e.mean_done = done / n;
  if (done > 0) e.mean_order_time = seconds / done;
  e.mean_collisions = collisions / n;
  e.total = seeds.empty() ? 0 : seeds.front().total;
  e.seeds = std::move(seeds);
  return e;
}

// More orders done; then fewer collisions (a robot that touches less is safer); then the lower mean
// order time.
bool better(const Evaluation& a, const Evaluation& b) {
  if (a.mean_done != b.mean_done) return a.mean_done > b.mean_done;
  if (a.mean_collisions != b.mean_collisions) return a.mean_collisions < b.mean_collisions;
  return a.mean_order_time < b.mean_order_time;
}

// The scalar NLopt maximises: orders done, then the two tie-breakers scaled so that neither can
// outweigh one order more on one seed (for up to 1000 seeds), and the order time not one collision.
double score(const Evaluation& e, double time_limit) {
  const double time = std::isfinite(e.mean_order_time) ? e.mean_order_time : time_limit;
  return e.mean_done - 1e-4 * e.mean_collisions / (1.0 + e.mean_collisions) -
         1e-7 * std::min(time / std::max(time_limit, 1.0), 1.0);
}

class Evaluator {
 public:
  Evaluator(const domains::Scenario& scenario, const reactor::PatternLibrary& library,
            const domains::ForksPlanLibrary* plans, domains::WorldKind world, std::string agents,
            std::vector<domains::Fault> faults, unsigned jobs)
      : scenario_(scenario),
        library_(library),
        plans_(plans),
        world_(world),
        agents_(std::move(agents)),
        faults_(std::move(faults)),
        jobs_(jobs) {}

  /// Every seed of `seeds` with dynamic selection set to `params`, or with static selection when
  /// `params` is empty.
  Evaluation evaluate(const std::optional<std::vector<std::pair<std::string, double>>>& params,
                      const SeedRange& seeds) const {
    std::vector<SeedResult> results(seeds.size());
    std::atomic<std::size_t> next{0};
    std::exception_ptr failure;
    std::mutex failure_mutex;
    auto work = [&] {
      for (std::size_t i = next++; i < results.size(); i = next++) {
        try {
          results[i] = run_seed(params, seeds.first + i);
        } catch (...) {
          const std::lock_guard<std::mutex> lock(failure_mutex);
          failure = std::current_exception();
        }
      }
    };
    const unsigned threads = std::max(1u, std::min<unsigned>(jobs_, static_cast<unsigned>(results.size())));
    std::vector<std::thread> pool;
    for (unsigned t = 1; t < threads; ++t)
      pool.emplace_back(work);
    work();
    for (std::thread& t : pool)
      t.join();
    if (failure) std::rethrow_exception(failure);
    return summarise(std::move(results));
  }

 private:
  SeedResult run_seed(const std::optional<std::vector<std::pair<std::string, double>>>& params,
                      std::uint64_t seed) const {
    domains::RunOptions options;
    options.world = world_;
    options.seed = seed;
    options.faults = faults_;
    if (params) {
      options.selection = [params = *params] {
        auto s = std::make_unique<reactor::DynamicPrioritySelection>();
        for (const auto& [name, value] : params)
          s->set_parameter(name, value);
        return s;
      };
    } else {
      options.selection = [] { return std::make_unique<reactor::StaticPrioritySelection>(); };
    }
    if (plans_ != nullptr)
      options.layers = agents_ == "cooperative" ? domains::forks_cooperative_layers(*plans_)
                                                : domains::forks_planning_layers(*plans_);
    if (agents_ == "cooperative") options.allocation = domains::contract_net_allocation();
    domains::Simulation simulation(scenario_, library_, std::move(options));
    const domains::RunSummary summary = simulation.run();
    SeedResult r;
    r.seed = seed;
    r.total = summary.orders_total;
    r.collisions = summary.collisions;
    for (const auto& o : summary.orders) {
      if (o.state != domains::OrderState::done) continue;
      ++r.done;
      r.order_seconds += o.finished - o.released;
    }
    return r;
  }

  const domains::Scenario& scenario_;
  const reactor::PatternLibrary& library_;
  const domains::ForksPlanLibrary* plans_;
  domains::WorldKind world_;
  std::string agents_;
  std::vector<domains::Fault> faults_;
  unsigned jobs_;
};

std::vector<std::pair<std::string, double>> values_of(
    const std::vector<reactor::SelectionParameter>& params) {
  std::vector<std::pair<std::string, double>> v;
  for (const auto& p : params)
    v.emplace_back(p.name, p.value);
  return v;
}

std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "-";
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", digits, v);
  return text;
}

std::string signed_fixed(double v, int digits) {
  if (!std::isfinite(v)) return "-";
  char text[64];
  std::snprintf(text, sizeof text, "%+.*f", digits, v);
  return text;
}

void print_table(std::ostream& out, const std::vector<std::vector<std::string>>& rows) {
  std::vector<std::size_t> width;
  for (const auto& row : rows)
    for (std::size_t i = 0; i < row.size(); ++i) {
      if (width.size() <= i) width.push_back(0);
      width[i] = std::max(width[i], row[i].size());
    }
  for (std::size_t r = 0; r < rows.size(); ++r) {
    out << "|";
    for (std::size_t i = 0; i < rows[r].size(); ++i)
      out << " " << rows[r][i] << std::string(width[i] - rows[r][i].size(), ' ') << " |";
    out << "\n";
    if (r == 0) {
      out << "|";
      for (std::size_t w : width)
        out << std::string(w + 2, '-') << "|";
      out << "\n";
    }
  }
}

int tune(const TuneCommandOptions& options) {
  std::string error;
  const std::optional<SeedRange> train = parse_seed_range(options.train_seeds, "--train-seeds", error);
  const std::optional<SeedRange> test =
      train ? parse_seed_range(options.test_seeds, "--test-seeds", error) : std::nullopt;
  if (!train || !test) {
    std::cerr << "interrap tune: error: " << error << "\n";
    return kExitUsage;
  }
  if (test->first <= train->last && train->first <= test->last) {
    std::cerr << "interrap tune: error: --test-seeds " << test->text() << " overlaps --train-seeds "
              << train->text() << ": the test seeds must be held out\n";
    return kExitUsage;
  }
  if (options.budget <= 0) {
    std::cerr << "interrap tune: error: --budget: at least 1 evaluation, not " << options.budget << "\n";
    return kExitUsage;
  }
  if (std::find_if(kAlgorithms.begin(), kAlgorithms.end(),
                   [&](const char* a) { return options.algorithm == a; }) == kAlgorithms.end()) {
    std::cerr << "interrap tune: error: --algorithm: '" << options.algorithm
              << "' is not one of the derivative-free NLopt algorithms with bounds: " << algorithm_list()
              << "\n";
    return kExitUsage;
  }

  kb::Diagnostics diagnostics;
  reactor::DynamicPrioritySelection start;
  if (!options.params.empty() && !read_params(options.params, start, diagnostics)) {
    std::cerr << diagnostics.format();
    return kExitUsage;
  }
  std::optional<domains::Scenario> scenario;
  if (options.scenario.empty()) {
    scenario =
        domains::parse_scenario(domains::embedded_file(kDefaultScenario), kDefaultScenario, diagnostics);
  } else {
    scenario = domains::load_scenario(options.scenario, diagnostics);
  }
  if (!scenario) {
    std::cerr << diagnostics.format();
    return kExitUsage;
  }
  std::vector<domains::Fault> faults;
  for (const std::string& spec : options.faults) {
    std::optional<domains::Fault> f = domains::parse_fault_option(spec, *scenario, error);
    if (!f) {
      std::cerr << "interrap tune: error: " << error << "\n";
      return kExitUsage;
    }
    faults.push_back(std::move(*f));
  }
  const domains::WorldKind world =
      options.world == "khepera" ? domains::WorldKind::khepera : domains::WorldKind::grid;
  const bool planned = options.agents != "reactive";
  reactor::PatternLibrary library;
  if (!domains::load_forklift_library(world, library, diagnostics, planned)) {
    std::cerr << diagnostics.format();
    return kExitUsage;
  }
  std::optional<domains::ForksPlanLibrary> plans;
  if (planned) {
    plans = domains::ForksPlanLibrary::load(diagnostics);
    if (!plans) {
      std::cerr << diagnostics.format();
      return kExitUsage;
    }
  }
  // Open the output before minutes of simulation, so a bad path is reported first.
  std::ofstream out_file(options.out, std::ios::binary);
  if (!out_file) {
    std::cerr << "interrap tune: error: -o: cannot write '" << options.out << "'\n";
    return kExitUsage;
  }

  const unsigned jobs = options.jobs > 0 ? options.jobs : std::max(1u, std::thread::hardware_concurrency());
  const Evaluator evaluator(*scenario, library, plans ? &*plans : nullptr, world, options.agents, faults,
                            jobs);
  const std::vector<reactor::SelectionParameter> defaults = reactor::DynamicPrioritySelection().parameters();
  const std::vector<reactor::SelectionParameter> start_params = start.parameters();
  const std::size_t n = start_params.size();
  std::vector<double> lower(n), upper(n), x(n), step(n);
  for (std::size_t i = 0; i < n; ++i) {
    lower[i] = start_params[i].lower;
    upper[i] = start_params[i].upper;
    x[i] = start_params[i].value;
    step[i] = (upper[i] - lower[i]) / 4.0;
  }
  auto params_at = [&](const std::vector<double>& at) {
    std::vector<reactor::SelectionParameter> p = start_params;
    for (std::size_t i = 0; i < n; ++i)
      p[i].value = std::clamp(at[i], lower[i], upper[i]);
    return p;
  };

  // Every point NLopt asks for, evaluated once: local algorithms may ask again for a point they had.
  std::map<std::vector<double>, Evaluation> cache;
  long long evaluations = 0;
  std::optional<Evaluation> best;
  std::vector<double> best_x = x;
  long long best_at = 0;
  const double time_limit = scenario->time_limit;
  auto objective = [&](const std::vector<double>& at) -> double {
    ++evaluations;
    auto it = cache.find(at);
    if (it == cache.end()) it = cache.emplace(at, evaluator.evaluate(values_of(params_at(at)), *train)).first;
    const Evaluation& e = it->second;
    if (!best || better(e, *best)) {
      best = e;
      best_x = at;
      best_at = evaluations;
    }
    if (!options.quiet) {
      std::cerr << "tune: evaluation " << evaluations << "/" << options.budget << ": done "
                << fixed(e.mean_done, 2) << "/" << e.total << ", order time " << fixed(e.mean_order_time, 1)
                << " s, collisions " << fixed(e.mean_collisions, 1) << "  (best " << fixed(best->mean_done, 2)
                << ", " << fixed(best->mean_order_time, 1) << " s, " << fixed(best->mean_collisions, 1)
                << " at evaluation " << best_at << ")\n";
    }
    return score(e, time_limit);
  };

  std::string stop_reason = "budget spent";
  try {
    // The starting point first (the defaults, or --params), so the result is never worse than it on
    // the training seeds; NLopt gets the rest of the budget.
    objective(x);
    if (options.budget > 1) {
      nlopt::srand(kNloptSeed);
      nlopt::opt opt(options.algorithm.c_str(), static_cast<unsigned>(n));
      opt.set_lower_bounds(lower);
      opt.set_upper_bounds(upper);
      opt.set_initial_step(step);
      opt.set_maxeval(static_cast<int>(std::min<long long>(options.budget - 1, 1000000)));
      opt.set_max_objective(
          [](unsigned dimension, const double* at, double* gradient, void* data) -> double {
            (void)gradient;  // derivative-free algorithms only: never asked for
            auto& f = *static_cast<decltype(objective)*>(data);
            return f(std::vector<double>(at, at + dimension));
          },
          &objective);
      double value = 0.0;
      std::vector<double> at = x;
      const nlopt::result result = opt.optimize(at, value);
      if (result != nlopt::MAXEVAL_REACHED)
        stop_reason =
            "NLopt stopped: " + std::string(nlopt_result_to_string(static_cast<nlopt_result>(result)));
    }
  } catch (const nlopt::roundoff_limited&) {
    stop_reason = "NLopt stopped: roundoff limited";
  } catch (const std::exception& e) {
    std::cerr << "interrap tune: error: " << e.what() << "\n";
    return kExitUsage;
  }
  const long long spent = evaluations;
  const std::vector<reactor::SelectionParameter> tuned = params_at(best_x);
  const Evaluation train_start = cache.at(x);
  const Evaluation train_tuned = *best;

  // The held-out seeds: static selection (what a run uses without a parameter file), the defaults
  // and the tuned parameters.
  const Evaluation test_static = evaluator.evaluate(std::nullopt, *test);
  const Evaluation test_defaults = evaluator.evaluate(values_of(defaults), *test);
  const Evaluation test_tuned = evaluator.evaluate(values_of(tuned), *test);

  std::ostream& out = std::cout;
  out << "tune: " << scenario->name << " (" << to_string(world) << " world, " << options.agents
      << " agents), DynamicPrioritySelection\n";
  out << "training seeds " << train->text() << ": " << spent << " evaluation" << (spent == 1 ? "" : "s")
      << " of " << options.algorithm << " (" << stop_reason << "), best at evaluation " << best_at << "\n";
  out << "training mean: start " << fixed(train_start.mean_done, 2) << " done, "
      << fixed(train_start.mean_order_time, 1) << " s, " << fixed(train_start.mean_collisions, 1)
      << " collisions; tuned " << fixed(train_tuned.mean_done, 2) << " done, "
      << fixed(train_tuned.mean_order_time, 1) << " s, " << fixed(train_tuned.mean_collisions, 1)
      << " collisions\n\n";
  std::vector<std::vector<std::string>> rows{{"parameter", "default", "start", "tuned", "range"}};
  for (std::size_t i = 0; i < n; ++i)
    rows.push_back({tuned[i].name, number_text(defaults[i].value), number_text(start_params[i].value),
                    fixed(tuned[i].value, 4),
                    "[" + number_text(tuned[i].lower) + ", " + number_text(tuned[i].upper) + "]"});
  print_table(out, rows);
  out << "\nheld-out seeds " << test->text() << " (orders done of " << test_defaults.total
      << ", collisions, mean order time):\n\n";
  rows = {{"seed", "static: done", "collisions", "time (s)", "defaults: done", "collisions", "time (s)",
           "tuned: done", "collisions", "time (s)"}};
  auto seed_cells = [](std::vector<std::string>& row, const SeedResult& r) {
    row.insert(row.end(),
               {std::to_string(r.done), std::to_string(r.collisions), fixed(r.mean_order_time(), 1)});
  };
  auto mean_cells = [](std::vector<std::string>& row, const Evaluation& e) {
    row.insert(row.end(), {fixed(e.mean_done, 2), fixed(e.mean_collisions, 1), fixed(e.mean_order_time, 1)});
  };
  for (std::size_t i = 0; i < test_defaults.seeds.size(); ++i) {
    std::vector<std::string> row{std::to_string(test_defaults.seeds[i].seed)};
    for (const Evaluation* e : {&test_static, &test_defaults, &test_tuned})
      seed_cells(row, e->seeds[i]);
    rows.push_back(std::move(row));
  }
  std::vector<std::string> mean_row{"mean"};
  for (const Evaluation* e : {&test_static, &test_defaults, &test_tuned})
    mean_cells(mean_row, *e);
  rows.push_back(std::move(mean_row));
  print_table(out, rows);
  auto same_runs = [](const Evaluation& e) {
    return std::all_of(e.seeds.begin(), e.seeds.end(), [&](const SeedResult& s) {
      return s.done == e.seeds.front().done && s.order_seconds == e.seeds.front().order_seconds &&
             s.collisions == e.seeds.front().collisions;
    });
  };
  if (world == domains::WorldKind::grid && faults.empty() && test_defaults.seeds.size() > 1 &&
      same_runs(test_defaults) && same_runs(test_tuned))
    out << "\nnote: every seed gave the same run: without faults the seed changes nothing in the grid world\n"
           "(it seeds the KHEPERA noise and the faults), so the held-out seeds repeat the training runs;\n"
           "add --fault drop:0.05 (or another seeded fault) or --world khepera to vary them\n";
  // The verdict of each comparison: the paired differences per held-out seed, with their 95%
  // intervals, so that a difference smaller than the seeds' scatter is not called a win.
  auto per_seed = [](const Evaluation& e, bool collisions) {
    std::vector<double> v;
    for (const SeedResult& s : e.seeds)
      v.push_back(static_cast<double>(collisions ? s.collisions : s.done));
    return v;
  };
  auto interval = [](const PairedDifference& d, int digits) {
    return signed_fixed(d.mean, digits) + " [" + signed_fixed(d.low, digits) + ", " +
           signed_fixed(d.high, digits) + "]";
  };
  auto verdict = [&](const Evaluation& other, std::string_view name) {
    const PairedDifference done = paired_difference(per_seed(test_tuned, false), per_seed(other, false));
    const PairedDifference collisions = paired_difference(per_seed(test_tuned, true), per_seed(other, true));
    const PairedVerdict v = paired_verdict(done, collisions);
    out << "tuned " << to_string(v) << " " << name
        << " on the held-out seeds (per seed, 95% interval): " << interval(done, 2) << " orders done, "
        << interval(collisions, 1) << " collisions, "
        << signed_fixed(test_tuned.mean_order_time - other.mean_order_time, 1) << " s mean order time\n";
    return v == PairedVerdict::worse;
  };
  const bool worse = verdict(test_static, "static selection");
  verdict(test_defaults, "the default parameters");

  const bool json = options.out.size() >= 5 && options.out.compare(options.out.size() - 5, 5, ".json") == 0;
  out_file << params_text(
      tuned, json, options.agents,
      {"interrap tune: DynamicPrioritySelection parameters (docs/cli.md)",
       "scenario: " + scenario->name + ", " + std::string(to_string(world)) + " world, " + options.agents +
           " agents",
       "training seeds " + train->text() + ", " + std::to_string(spent) + " evaluations of " +
           options.algorithm + ": " + fixed(train_tuned.mean_done, 2) + " orders done",
       "held-out seeds " + test->text() + ": static " + fixed(test_static.mean_done, 2) + " done, " +
           fixed(test_static.mean_collisions, 1) + " collisions; tuned " + fixed(test_tuned.mean_done, 2) +
           " done, " + fixed(test_tuned.mean_collisions, 1) + " collisions"});
  out_file.close();
  if (!out_file) {
    std::cerr << "interrap tune: error: -o: cannot write '" << options.out << "'\n";
    return kExitUsage;
  }
  out << "tuned parameters written to " << options.out << "\n";
  return worse ? kExitGoalNotReached : kExitOk;
}

}  // namespace

bool read_selection_params(const std::string& path, reactor::DynamicPrioritySelection& selection,
                           kb::Diagnostics& diagnostics, std::vector<std::string>* agents) {
  return read_params(path, selection, diagnostics, agents);
}

void add_tune_command(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<TuneCommandOptions>();
  CLI::App* tune_app = app.add_subcommand(
      "tune", "Tune the degree-of-satisfaction priorities of pattern selection with NLopt");
  tune_app->footer(
      "Tunes the DynamicPrioritySelection parameters over the training seeds (score: orders done, then\n"
      "fewer collisions, then the lower mean order time), then compares static selection, the defaults\n"
      "and tuned on the held-out test seeds by the paired differences per seed and their 95% intervals\n"
      "(a difference within the seeds' scatter is no win). Without SCENARIO, tunes on\n"
      "domains/forks/scenarios/crowded.yaml (built in). Exit 0 when tuned is not significantly worse\n"
      "than static selection on the test seeds, 1 when it is, 2 for input errors.\n\n"
      "Examples:\n  interrap tune -o tuned.yaml\n"
      "  interrap tune domains/forks/scenarios/tiny.yaml --budget 10 --train-seeds 1..3 --test-seeds 11..13\n"
      "  interrap tune --params tuned.yaml --algorithm LN_BOBYQA --budget 30 -o tuned2.yaml");
  tune_app->add_option("scenario", options->scenario, "Scenario file (YAML)");
  tune_app->add_option("--world", options->world, "The world the agents act in")
      ->check(CLI::IsMember({"grid", "khepera"}))
      ->capture_default_str();
  tune_app->add_option("--agents", options->agents, "The agents' layers, as for interrap run")
      ->check(CLI::IsMember(kAgentTypes))
      ->capture_default_str();
  tune_app->add_option("--fault", options->faults,
                       "Inject a fault in every run (repeatable), as for interrap run: drop:0.05 makes the "
                       "seeds matter in the grid world");
  tune_app
      ->add_option("--train-seeds,--seeds", options->train_seeds, "Seeds the parameters are tuned on, A..B")
      ->capture_default_str();
  tune_app
      ->add_option("--test-seeds,--holdout", options->test_seeds,
                   "Held-out seeds static, defaults and tuned are compared on")
      ->capture_default_str();
  tune_app->add_option("--budget,--evals", options->budget, "Evaluations (each runs every training seed)")
      ->capture_default_str();
  tune_app->add_option("--algorithm", options->algorithm, "NLopt algorithm: " + algorithm_list())
      ->capture_default_str();
  tune_app->add_option("--params", options->params, "Start from the parameters of this file (YAML or JSON)");
  tune_app->add_option("-o,--out", options->out, "Write the tuned parameters here (.json: JSON, else YAML)")
      ->capture_default_str();
  tune_app->add_option("--jobs", options->jobs, "Simulations run at once (default: one per core)");
  tune_app->add_flag("--quiet", options->quiet, "No progress line per evaluation on stderr");
  tune_app->callback([options, &exit_code] { exit_code = tune(*options); });
}

}  // namespace interrap::cli
