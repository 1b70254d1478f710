#include "domains/faults.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <utility>

#include "domains/khepera/khepera_world.h"
#include "domains/scenario.h"
#include "kb/hash.h"
#include "kb/spelling.h"

namespace interrap::domains {

std::string_view to_string(Wheel w) {
  return w == Wheel::left ? "left" : "right";
}

std::string_view to_string(Fault::Kind kind) {
  switch (kind) {
    case Fault::Kind::crash:
      return "crash";
    case Fault::Kind::wheel_stops:
      return "wheel_stops";
    case Fault::Kind::sensor_dead:
      return "sensor_dead";
    case Fault::Kind::sensor_noise:
      return "sensor_noise";
    case Fault::Kind::message_drop:
      return "message_drop";
    case Fault::Kind::message_delay:
      return "message_delay";
    case Fault::Kind::truck_leaves:
      return "truck_leaves";
  }
  return "crash";
}

bool is_timed(Fault::Kind kind) {
  return kind != Fault::Kind::message_drop && kind != Fault::Kind::message_delay;
}

namespace {

// The kinds of the compact form, in Fault::Kind order.
constexpr std::array<std::string_view, 7> kOptionKinds{"crash", "wheel", "sensor-dead", "sensor-noise",
                                                       "drop",  "delay", "truck"};

// A number as the scenario's messages write it: whole numbers in full (10000000, not 1e+07), others in
// the shortest form that reads back as the same double.
std::string number_text(double v) {
  if (v == std::floor(v) && std::fabs(v) < 1e15) return std::to_string(static_cast<std::int64_t>(v));
  std::array<char, 32> buffer;
  const auto [end, ec] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), v);
  return ec == std::errc() ? std::string(buffer.data(), end) : std::string("0");
}

std::vector<std::string_view> split(std::string_view text, char separator) {
  std::vector<std::string_view> parts;
  for (;;) {
    const std::size_t at = text.find(separator);
    parts.push_back(text.substr(0, at));
    if (at == std::string_view::npos) return parts;
    text.remove_prefix(at + 1);
  }
}

// A finite decimal number as the scenario writes one (digits, '.', an exponent, a sign).
std::optional<double> parse_number(std::string_view text) {
  if (text.size() > 1 && text[0] == '+' && text[1] != '-') text.remove_prefix(1);
  if (text.empty() || text.find_first_not_of("0123456789.eE-+") != std::string_view::npos)
    return std::nullopt;
  double value = 0;
  const auto [end, ec] =
      std::from_chars(text.data(), text.data() + text.size(), value, std::chars_format::general);
  if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) return std::nullopt;
  return value;
}

std::optional<std::int64_t> parse_integer(std::string_view text) {
  if (text.empty() || text.find_first_not_of("0123456789") != std::string_view::npos) return std::nullopt;
  std::int64_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

// Parses one --fault spec; every failure throws its message, which parse_fault_option prefixes with the
// spec.
class OptionParser {
 public:
  struct Failure {
    std::string message;
  };

  explicit OptionParser(const Scenario& scenario) : scenario_(scenario) {}

  Fault parse(std::string_view spec) {
    const std::size_t colon = spec.find(':');
    if (colon == std::string_view::npos) {
      fail(
          "expected KIND:..., for example crash:f2@120; the kinds are crash, wheel, sensor-dead, "
          "sensor-noise, drop, delay and truck");
    }
    const std::string_view kind = spec.substr(0, colon);
    const auto known = std::find(kOptionKinds.begin(), kOptionKinds.end(), kind);
    if (known == kOptionKinds.end()) {
      fail("unknown fault kind '" + std::string(kind) + "'" + kb::did_you_mean(kind, kOptionKinds) +
           "; the kinds are crash, wheel, sensor-dead, sensor-noise, drop, delay and truck");
    }
    Fault fault;
    fault.kind = static_cast<Fault::Kind>(known - kOptionKinds.begin());
    std::string_view rest = spec.substr(colon + 1);
    switch (fault.kind) {
      case Fault::Kind::message_drop: {
        const std::size_t at = rest.find('@');
        fault.probability = number(rest.substr(0, at), "the drop probability", 0.0, 1.0);
        if (at != std::string_view::npos) read_window(rest.substr(at + 1), fault);
        return fault;
      }
      case Fault::Kind::message_delay:
        if (rest.find('@') != std::string_view::npos)
          fail("a delay takes no time: messages are delayed for the whole run (delay:SECONDS)");
        fault.delay = number(rest, "the delay", 0.0, kMaxMessageDelay);
        return fault;
      default:
        break;
    }
    const std::size_t at = rest.rfind('@');
    if (at == std::string_view::npos)
      fail("missing '@TIME': say when it happens, as in " + example(fault.kind));
    fault.at = number(rest.substr(at + 1), "the time", 0.0, kMaxFaultTime);
    const std::vector<std::string_view> args = split(rest.substr(0, at), ':');
    const std::size_t expected =
        fault.kind == Fault::Kind::wheel_stops || fault.kind == Fault::Kind::sensor_dead ? 2
        : fault.kind == Fault::Kind::sensor_noise                                        ? 3
                                                                                         : 1;
    if (args.size() != expected) {
      fail("expected " + example(fault.kind) + ", found " + std::to_string(args.size()) +
           (args.size() == 1 ? " value" : " values") + " before '@'");
    }
    if (fault.kind == Fault::Kind::truck_leaves) {
      fault.truck_index = find(scenario_.trucks, args[0], "truck");
      fault.truck = scenario_.trucks[fault.truck_index].id;
      return fault;
    }
    fault.robot_index = find(scenario_.forklifts, args[0], "forklift");
    fault.robot = scenario_.forklifts[fault.robot_index].id;
    if (fault.kind == Fault::Kind::wheel_stops) {
      if (args[1] == "left") {
        fault.wheel = Wheel::left;
      } else if (args[1] == "right") {
        fault.wheel = Wheel::right;
      } else {
        static constexpr std::array<std::string_view, 2> kWheels{"left", "right"};
        fail("expected a wheel (left or right), found '" + std::string(args[1]) + "'" +
             kb::did_you_mean(args[1], kWheels));
      }
    }
    if (fault.kind == Fault::Kind::sensor_dead || fault.kind == Fault::Kind::sensor_noise)
      fault.sensor = static_cast<int>(integer(args[1], "the sensor", 0, kFaultSensorCount - 1));
    if (fault.kind == Fault::Kind::sensor_noise)
      fault.amplitude = static_cast<int>(integer(args[2], "the amplitude", 1, kMaxNoiseAmplitude));
    return fault;
  }

 private:
  [[noreturn]] static void fail(std::string message) { throw Failure{std::move(message)}; }

  static std::string example(Fault::Kind kind) {
    switch (kind) {
      case Fault::Kind::crash:
        return "crash:ROBOT@TIME";
      case Fault::Kind::wheel_stops:
        return "wheel:ROBOT:left|right@TIME";
      case Fault::Kind::sensor_dead:
        return "sensor-dead:ROBOT:SENSOR@TIME";
      case Fault::Kind::sensor_noise:
        return "sensor-noise:ROBOT:SENSOR:AMPLITUDE@TIME";
      case Fault::Kind::message_drop:
        return "drop:PROBABILITY[@FROM[..UNTIL]]";
      case Fault::Kind::message_delay:
        return "delay:SECONDS";
      case Fault::Kind::truck_leaves:
        return "truck:TRUCK@TIME";
    }
    return {};
  }

  static double number(std::string_view text, const std::string& what, double min, double max) {
    const auto v = parse_number(text);
    if (!v) fail(what + " must be a number, found '" + std::string(text) + "'");
    if (*v < min || *v > max) {
      fail(what + " must be between " + number_text(min) + " and " + number_text(max) + ", found " +
           std::string(text));
    }
    return *v;
  }

  static std::int64_t integer(std::string_view text, const std::string& what, std::int64_t min,
                              std::int64_t max) {
    const auto v = parse_integer(text);
    if (!v || *v < min || *v > max) {
      fail(what + " must be an integer from " + std::to_string(min) + " to " + std::to_string(max) +
           ", found '" + std::string(text) + "'");
    }
    return *v;
  }

  // FROM, FROM..UNTIL or ..UNTIL
  static void read_window(std::string_view text, Fault& fault) {
    const std::size_t dots = text.find("..");
    if (text.empty() || (dots == 0 && text.size() == 2))
      fail("expected FROM, FROM..UNTIL or ..UNTIL after '@'");
    if (dots != 0) fault.from = number(text.substr(0, dots), "the start of the drops", 0.0, kMaxFaultTime);
    if (dots == std::string_view::npos) return;
    const double until = number(text.substr(dots + 2), "the end of the drops", 0.0, kMaxFaultTime);
    if (until <= fault.from)
      fail("the drops end at " + number_text(until) + ", not later than they start (" +
           number_text(fault.from) + ")");
    fault.until = until;
  }

  // The index of the forklift or truck `id`; an unknown one fails with the closest known id.
  template <typename Things>
  static std::size_t find(const Things& things, std::string_view id, std::string_view noun) {
    for (std::size_t i = 0; i < things.size(); ++i) {
      if (things[i].id == id) return i;
    }
    std::vector<std::string_view> ids;
    for (const auto& t : things)
      ids.push_back(t.id);
    fail("unknown " + std::string(noun) + " '" + std::string(id) + "'" + kb::did_you_mean(id, ids));
  }

  const Scenario& scenario_;
};

}  // namespace

std::string to_string(const Fault& f) {
  const std::string at = "@" + number_text(f.at);
  switch (f.kind) {
    case Fault::Kind::crash:
      return "crash:" + f.robot + at;
    case Fault::Kind::wheel_stops:
      return "wheel:" + f.robot + ":" + std::string(to_string(f.wheel)) + at;
    case Fault::Kind::sensor_dead:
      return "sensor-dead:" + f.robot + ":" + std::to_string(f.sensor) + at;
    case Fault::Kind::sensor_noise:
      return "sensor-noise:" + f.robot + ":" + std::to_string(f.sensor) + ":" + std::to_string(f.amplitude) +
             at;
    case Fault::Kind::message_drop: {
      std::string text = "drop:" + number_text(f.probability);
      if (f.from > 0.0 || f.until) text += "@" + (f.from > 0.0 ? number_text(f.from) : std::string());
      if (f.until) text += ".." + number_text(*f.until);
      return text;
    }
    case Fault::Kind::message_delay:
      return "delay:" + number_text(f.delay);
    case Fault::Kind::truck_leaves:
      return "truck:" + f.truck + at;
  }
  return {};
}

std::optional<Fault> parse_fault_option(std::string_view spec, const Scenario& scenario, std::string& error) {
  const std::string shown(spec.substr(0, kMaxFaultSpecLength));
  if (spec.size() > kMaxFaultSpecLength) {
    error = "--fault '" + shown + "...': longer than " + std::to_string(kMaxFaultSpecLength) +
            " characters; one --fault names one fault";
    return std::nullopt;
  }
  try {
    return OptionParser(scenario).parse(spec);
  } catch (const OptionParser::Failure& failure) {
    error = "--fault '" + shown + "': " + failure.message;
    return std::nullopt;
  }
}

void advance_truck_departures(Scenario& scenario, std::span<const Fault> faults) {
  for (const Fault& f : faults) {
    if (f.kind != Fault::Kind::truck_leaves || f.truck_index >= scenario.trucks.size()) continue;
    Truck& t = scenario.trucks[f.truck_index];
    if (!t.leaves_at || f.at < *t.leaves_at) t.leaves_at = f.at;
  }
}

void apply_fault(const Fault& f, khepera::KheperaWorld& world) {
  if (f.robot_index >= world.robot_count()) return;
  switch (f.kind) {
    case Fault::Kind::crash:
      world.crash(f.robot_index);
      break;
    case Fault::Kind::wheel_stops:
      world.stop_wheel(f.robot_index, f.wheel);
      break;
    case Fault::Kind::sensor_dead:
      world.kill_sensor(f.robot_index, f.sensor);
      break;
    case Fault::Kind::sensor_noise:
      world.add_sensor_noise(f.robot_index, f.sensor, f.amplitude);
      break;
    case Fault::Kind::message_drop:
    case Fault::Kind::message_delay:
    case Fault::Kind::truck_leaves:
      break;
  }
}

// --- FaultSchedule -----------------------------------------------------------------------------------

FaultSchedule::FaultSchedule(std::vector<Fault> faults, std::uint64_t seed)
    : faults_(std::move(faults)), rng_(kb::mix(seed ^ 0x6661756c7473ULL)) {  // "faults"
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    if (is_timed(faults_[i].kind)) timed_.push_back(i);
  }
  std::stable_sort(timed_.begin(), timed_.end(),
                   [&](std::size_t a, std::size_t b) { return faults_[a].at < faults_[b].at; });
}

FaultSchedule::FaultSchedule(const Scenario& scenario, std::vector<Fault> options,
                             std::optional<std::uint64_t> seed)
    : FaultSchedule(
          [&] {
            std::vector<Fault> all = scenario.faults;
            all.insert(all.end(), std::make_move_iterator(options.begin()),
                       std::make_move_iterator(options.end()));
            return all;
          }(),
          seed.value_or(scenario.seed)) {}

std::vector<const Fault*> FaultSchedule::due(double now) {
  // 1 ns of slack: a world's time is a step count divided by its rate, which may round below a fault
  // time written as a decimal.
  constexpr double kSlack = 1e-9;
  std::vector<const Fault*> out;
  while (next_ < timed_.size() && faults_[timed_[next_]].at <= now + kSlack)
    out.push_back(&faults_[timed_[next_++]]);
  return out;
}

double FaultSchedule::message_drop_probability(double now) const {
  double kept = 1.0;
  for (const Fault& f : faults_) {
    if (f.kind != Fault::Kind::message_drop || now < f.from || (f.until && now >= *f.until)) continue;
    kept *= 1.0 - f.probability;
  }
  return 1.0 - kept;
}

double FaultSchedule::message_delay() const {
  for (auto f = faults_.rbegin(); f != faults_.rend(); ++f) {
    if (f->kind == Fault::Kind::message_delay) return f->delay;
  }
  return 0.0;
}

bool FaultSchedule::drop_message(double now) {
  const double p = message_drop_probability(now);
  if (p <= 0.0) return false;
  ++draws_;
  // 53 random bits as a double in [0, 1): the same on every platform, unlike the distributions of
  // <random>, whose algorithms the standard leaves to the library.
  const double u = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
  const bool drop = u < p;
  if (drop) ++dropped_;
  return drop;
}

}  // namespace interrap::domains
