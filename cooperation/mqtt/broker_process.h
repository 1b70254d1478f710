#pragma once
// A mosquitto broker run as a child process on a free loopback port, from the shipped configuration
// (cooperation/mqtt/broker/mosquitto.conf) with its listener, paths and user replaced: what the MQTT
// tests and benchmarks talk to, and what `interrap run --processes` would start.

#include <chrono>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <sys/types.h>

namespace interrap::cooperation {

/// The broker could not be set up or started; the message says why, with the end of its log.
class BrokerError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What to start.
struct BrokerProcessOptions {
  std::filesystem::path config_template;  ///< the shipped mosquitto.conf
  std::filesystem::path acl;              ///< the shipped ACL file
  std::filesystem::path work_dir;         ///< created; holds the configuration, passwords, database, log
  std::vector<std::pair<std::string, std::string>> users;  ///< user name (agent) and password
  int port = 0;                                            ///< 0: pick a free loopback port
  std::string broker;                                      ///< the mosquitto binary; empty: find_broker()
};

/// One broker process. Not thread-safe. The destructor kills the broker if it still runs.
class BrokerProcess {
 public:
  /// The mosquitto binary: $INTERRAP_MOSQUITTO, else `mosquitto` on PATH, else /usr/sbin/mosquitto;
  /// empty when none is executable.
  static std::string find_broker();
  /// A TCP port on 127.0.0.1 that nothing listened on a moment ago.
  static int free_port();

  /// Writes the configuration and the password file (with mosquitto_passwd). Throws BrokerError.
  explicit BrokerProcess(BrokerProcessOptions options);
  ~BrokerProcess();
  BrokerProcess(const BrokerProcess&) = delete;
  BrokerProcess& operator=(const BrokerProcess&) = delete;

  /// Starts the broker and waits until it accepts connections (at most 10 s). Throws BrokerError.
  void start();
  /// SIGTERM and wait: the broker saves its database on the way out.
  void stop();
  /// SIGKILL and wait: a crash, nothing saved beyond the last autosave.
  void kill();
  /// Asks the running broker to write its persistence database now (SIGUSR1) and waits until the file
  /// is newer than before, at most `timeout`; false when it was not written in time. What a test runs
  /// before a kill, so that what the broker held is on disk however loaded the machine is (the
  /// one-second autosave is a lower bound only).
  bool save_database(std::chrono::milliseconds timeout = std::chrono::seconds(10));
  bool running() const { return pid_ > 0; }

  int port() const { return port_; }
  /// The generated configuration file.
  const std::filesystem::path& config() const { return config_; }
  /// What the broker wrote to stderr so far.
  std::string log() const;

 private:
  void signal_and_wait(int signal);

  BrokerProcessOptions options_;
  std::filesystem::path config_;
  std::filesystem::path log_;
  int port_ = 0;
  pid_t pid_ = -1;
};

}  // namespace interrap::cooperation
