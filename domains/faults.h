#pragma once
// Injected faults (issue 8, "Faults in the worlds"): a robot crashes, one wheel motor stops, an IR
// proximity sensor dies or reads noise, messages between agents are dropped with a probability or
// delayed, a truck leaves early. A scenario lists them in its `faults:` section (docs/scenario.md) and
// `interrap run --fault SPEC` adds more (parse_fault_option); a FaultSchedule tells the simulation when
// each one happens.
//
// How the simulation uses this (domains/simulation.cpp; a run is deterministic, so every call below
// happens at a fixed point of the step):
//
//   At construction:
//     FaultSchedule schedule(scenario, option_faults, seed);   // seed: RunOptions::seed or scenario.seed
//     // Optional: fold the truck departures into the scenario copy the worlds are built from, so that
//     // the worlds' own `leaves_at` handling (and the dispatcher's trucks_leave) does the rest:
//     advance_truck_departures(scenario_copy, schedule.faults());
//   Once per world step, after the world stepped, with now = the world's time():
//     for (const Fault* f : schedule.due(now)) {
//       apply_fault(*f, khepera_world);  // KHEPERA world only: crash, wheel, sensors
//       if (f->kind == Fault::Kind::crash) ...         // stop agent f->robot_index, re-allocate its order
//       if (f->kind == Fault::Kind::truck_leaves) ...  // dock.truck_leaves(f->truck) and fail its open
//     }                                                // orders, unless advance_truck_departures did it
//     In the grid world only crash and truck_leaves have an effect; wheel and sensor faults are
//     KHEPERA hardware faults and are ignored there.
//   For every message an agent sends, at its send time now:
//     if (schedule.drop_message(now)) -> the message is lost (count it);
//     else deliver it at now + schedule.message_delay() (0: at once, as without faults).
//
// Everything is deterministic: due() depends on the time only, drop_message() on the seed and the
// sequence of its calls.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "kb/diagnostic.h"

namespace interrap::domains {

struct Scenario;

namespace khepera {
class KheperaWorld;
}
/// A drive wheel of a KHEPERA robot.
enum class Wheel : std::uint8_t { left, right };
std::string_view to_string(Wheel w);

/// One injected fault. The fields a kind does not use keep their defaults.
struct Fault {
  enum class Kind : std::uint8_t {
    crash,          ///< robot stops for good at `at`: it ignores every command, its agent stops
    wheel_stops,    ///< robot's `wheel` motor stops at `at`: that wheel's speed stays 0
    sensor_dead,    ///< robot's IR proximity sensor `sensor` reads 0 from `at` on
    sensor_noise,   ///< robot's IR sensor `sensor` reads off by up to +-`amplitude` from `at` on
    message_drop,   ///< every message sent in [from, until) is lost with `probability`
    message_delay,  ///< every message arrives `delay` seconds after it was sent
    truck_leaves,   ///< `truck` drives off at `at` (earlier than its `leaves:`, or although it stays)
  };
  Kind kind = Kind::crash;
  std::string robot;            ///< the forklift's id: crash, wheel_stops, sensor_dead, sensor_noise
  std::size_t robot_index = 0;  ///< its index in Scenario::forklifts, which is its world robot index
  Wheel wheel = Wheel::left;    ///< wheel_stops
  int sensor = 0;               ///< sensor_dead, sensor_noise: 0..7, K-Team's numbering
  int amplitude = 0;            ///< sensor_noise: 1..1023, in reading units
  double at = 0.0;              ///< the timed kinds: seconds of simulated time when it happens
  double probability = 0.0;     ///< message_drop: 0..1
  double from = 0.0;            ///< message_drop: active from this time ...
  std::optional<double> until;  ///< ... to this time (exclusive); absent: to the end of the run
  double delay = 0.0;           ///< message_delay: seconds
  std::string truck;            ///< truck_leaves: the truck's id
  std::size_t truck_index = 0;  ///< its index in Scenario::trucks
  kb::SourcePosition position;  ///< the entry in the scenario file; unknown for a --fault option
};

std::string_view to_string(Fault::Kind kind);
/// True for the kinds that happen at a time (`at`) and that FaultSchedule::due() returns: crash,
/// wheel_stops, sensor_dead, sensor_noise, truck_leaves.
bool is_timed(Fault::Kind kind);
/// The fault in the compact form of parse_fault_option ("crash:f2@120"), which parses back to it.
std::string to_string(const Fault& fault);

/// kMaxFaults: a scenario lists at most this many faults; more is refused with an error. Each costs a
/// few dozen bytes and FaultSchedule::due() is amortised constant per fault, so the bound is about
/// files written by hand or by a script gone wrong.
inline constexpr std::size_t kMaxFaults = 10000;
/// kMaxFaultTime: fault times are at most 10,000,000 s of simulated time, the scenario's bound on times.
inline constexpr double kMaxFaultTime = 1e7;
/// kMaxMessageDelay: a message is delayed at most an hour of simulated time. The simulation keeps a
/// delayed message until it is due, so the delay bounds the messages in flight (rate x delay).
inline constexpr double kMaxMessageDelay = 3600.0;
/// kMaxNoiseAmplitude: IR readings are 0..1023, so noise of more than 1023 says nothing more.
inline constexpr int kMaxNoiseAmplitude = 1023;
/// kFaultSensorCount: the KHEPERA's eight IR proximity sensors, numbered 0..7.
inline constexpr int kFaultSensorCount = 8;
/// kMaxFaultSpecLength: a --fault option is at most this long; it names one fault.
inline constexpr std::size_t kMaxFaultSpecLength = 256;

/// Parses the compact form of one fault, as `interrap run --fault SPEC` takes it:
///
///   crash:ROBOT@T                 crash:f2@120
///   wheel:ROBOT:left|right@T      wheel:f1:left@60
///   sensor-dead:ROBOT:I@T         sensor-dead:f3:2@0
///   sensor-noise:ROBOT:I:A@T      sensor-noise:f3:0:300@10
///   drop:P[@FROM[..UNTIL]]        drop:0.1   drop:0.5@20..60   drop:1@..30
///   delay:SECONDS                 delay:2.5
///   truck:TRUCK@T                 truck:t2@300
///
/// with the values and bounds of the scenario's `faults:` section; robots and trucks are looked up in
/// `scenario`. On error returns nothing and sets `error` to a message naming the spec and what is wrong
/// ("--fault 'crash:f9@1': unknown forklift 'f9': did you mean 'f1'?").
std::optional<Fault> parse_fault_option(std::string_view spec, const Scenario& scenario, std::string& error);

/// Moves each truck's `leaves_at` in `scenario` forward to the earliest truck_leaves fault of that truck
/// in `faults` (a fault later than the truck's own departure changes nothing). `faults` must refer to
/// this scenario's trucks (truck_index).
void advance_truck_departures(Scenario& scenario, std::span<const Fault> faults);

/// Applies one robot fault to the KHEPERA world: crash, wheel_stops, sensor_dead and sensor_noise call
/// the world's hooks (KheperaWorld::crash, stop_wheel, kill_sensor, add_sensor_noise); idempotent. The
/// other kinds are not robot faults and are ignored: a truck's departure fails orders, which the
/// simulation does (or advance_truck_departures before the run).
void apply_fault(const Fault& fault, khepera::KheperaWorld& world);

/// When the faults of a run happen. Built once per run; not thread-safe.
class FaultSchedule {
 public:
  FaultSchedule() = default;
  /// The faults in the order given; `seed` seeds drop_message().
  FaultSchedule(std::vector<Fault> faults, std::uint64_t seed);
  /// The scenario's faults, then `options` (the --fault options, in command-line order); seeded with
  /// `seed`, or the scenario's seed when absent.
  FaultSchedule(const Scenario& scenario, std::vector<Fault> options = {},
                std::optional<std::uint64_t> seed = std::nullopt);

  /// The timed faults (is_timed) whose time has come, `at <= now` (to within 1 ns), that no earlier
  /// call returned: each fault once, by time, faults of one time in the order given. The pointers stay
  /// valid as long as the schedule. Call with non-decreasing `now`.
  std::vector<const Fault*> due(double now);
  /// The probability that a message sent at `now` is lost: the message_drop faults active at `now`
  /// combined as independent losses, 1 - (1 - p1)(1 - p2)...; 0 without any.
  double message_drop_probability(double now) const;
  /// The delay of every message in seconds: the last message_delay fault given (so a --fault delay
  /// overrides the scenario's); 0 without any.
  double message_delay() const;
  /// One seeded draw: true when the message sent at `now` is lost. Draws only while the drop
  /// probability at `now` is above 0, so a run without drops draws nothing.
  bool drop_message(double now);

  const std::vector<Fault>& faults() const { return faults_; }
  bool empty() const { return faults_.empty(); }
  /// Timed faults not yet returned by due().
  std::size_t pending() const { return timed_.size() - next_; }
  /// Draws of drop_message() so far, and how many of them dropped the message.
  std::uint64_t drop_draws() const { return draws_; }
  std::uint64_t dropped() const { return dropped_; }

 private:
  std::vector<Fault> faults_;
  std::vector<std::size_t> timed_;  // indices into faults_ of the timed faults, by (at, index)
  std::size_t next_ = 0;            // timed_[next_] is the next fault due
  std::mt19937_64 rng_;
  std::uint64_t draws_ = 0;
  std::uint64_t dropped_ = 0;
};

}  // namespace interrap::domains
