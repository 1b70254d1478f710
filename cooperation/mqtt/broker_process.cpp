#include "cooperation/mqtt/broker_process.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <pwd.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

namespace interrap::cooperation {
namespace {

bool executable(const std::string& path) {
  return !path.empty() && ::access(path.c_str(), X_OK) == 0;
}

std::string find_program(const std::string& name, const std::string& fallback) {
  if (const char* path = std::getenv("PATH")) {
    std::stringstream dirs(path);
    std::string dir;
    while (std::getline(dirs, dir, ':')) {
      const std::string candidate = dir + "/" + name;
      if (!dir.empty() && executable(candidate)) return candidate;
    }
  }
  return executable(fallback) ? fallback : std::string();
}

// Runs `argv` to the end with stdout and stderr into `log`; its exit status, or -1.
int run(const std::vector<std::string>& argv, const std::filesystem::path& log) {
  const pid_t pid = ::fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0600);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
    }
    std::vector<char*> args;
    for (const auto& a : argv)
      args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execv(args[0], args.data());
    ::_exit(127);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

bool accepts_connections(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return false;
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const bool ok = ::connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0;
  ::close(fd);
  return ok;
}

std::string tail(const std::string& text, std::size_t lines) {
  std::size_t pos = text.size();
  while (lines-- > 0 && pos > 0) {
    pos = text.rfind('\n', pos - 1);
    if (pos == std::string::npos) return text;
  }
  return text.substr(pos);
}

}  // namespace

std::string BrokerProcess::find_broker() {
  if (const char* chosen = std::getenv("INTERRAP_MOSQUITTO"); chosen != nullptr && *chosen != '\0')
    return executable(chosen) ? std::string(chosen) : std::string();
  return find_program("mosquitto", "/usr/sbin/mosquitto");
}

int BrokerProcess::free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw BrokerError(std::string("cannot open a socket: ") + std::strerror(errno));
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = 0;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t length = sizeof address;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) != 0) {
    const std::string error = std::strerror(errno);
    ::close(fd);
    throw BrokerError("cannot find a free loopback port: " + error);
  }
  ::close(fd);
  return ntohs(address.sin_port);
}

BrokerProcess::BrokerProcess(BrokerProcessOptions options) : options_(std::move(options)) {
  if (options_.broker.empty()) options_.broker = find_broker();
  if (!executable(options_.broker))
    throw BrokerError(
        "no mosquitto broker found: install the Debian package 'mosquitto' or set INTERRAP_MOSQUITTO");
  std::error_code ec;
  std::filesystem::create_directories(options_.work_dir / "persistence", ec);
  if (ec) throw BrokerError("cannot create " + options_.work_dir.string() + ": " + ec.message());
  port_ = options_.port != 0 ? options_.port : free_port();
  config_ = options_.work_dir / "mosquitto.conf";
  log_ = options_.work_dir / "broker.log";

  // The password file, one mosquitto_passwd call per user (it hashes with PBKDF2-SHA512).
  const std::filesystem::path passwords = options_.work_dir / "passwords";
  std::filesystem::remove(passwords, ec);
  const std::string passwd_program = find_program("mosquitto_passwd", "/usr/bin/mosquitto_passwd");
  if (passwd_program.empty())
    throw BrokerError("no mosquitto_passwd found: install the Debian package 'mosquitto'");
  bool first = true;
  for (const auto& [user, password] : options_.users) {
    std::vector<std::string> argv{passwd_program};
    if (first) argv.push_back("-c");
    argv.insert(argv.end(), {"-b", passwords.string(), user, password});
    if (run(argv, log_) != 0)
      throw BrokerError("mosquitto_passwd failed for user " + user + ":" + tail(log(), 5));
    first = false;
  }
  if (options_.users.empty()) std::ofstream(passwords).flush();

  // The shipped configuration with what differs here replaced.
  std::ifstream in(options_.config_template);
  if (!in) throw BrokerError("cannot read the broker configuration " + options_.config_template.string());
  const std::set<std::string> replaced{"listener", "password_file", "acl_file", "persistence_location",
                                       "user",     "log_dest",      "pid_file"};
  std::ostringstream out;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string key;
    words >> key;
    if (!replaced.contains(key)) out << line << '\n';
  }
  const passwd* me = ::getpwuid(::geteuid());
  out << "# Replaced for this run by BrokerProcess.\n"
      << "listener " << port_ << " 127.0.0.1\n"
      << "password_file " << passwords.string() << '\n'
      << "acl_file " << options_.acl.string() << '\n'
      << "persistence_location " << (options_.work_dir / "persistence").string() << "/\n"
      << "user " << (me != nullptr ? me->pw_name : "root") << '\n'
      << "log_dest stderr\n";
  std::ofstream(config_) << out.str();
}

BrokerProcess::~BrokerProcess() {
  if (running()) signal_and_wait(SIGKILL);
}

void BrokerProcess::start() {
  if (running()) return;
  const pid_t pid = ::fork();
  if (pid < 0) throw BrokerError(std::string("cannot fork the broker: ") + std::strerror(errno));
  if (pid == 0) {
    const int fd = ::open(log_.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0600);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
    }
    ::execl(options_.broker.c_str(), options_.broker.c_str(), "-c", config_.c_str(),
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  pid_ = pid;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      throw BrokerError("the broker " + options_.broker + " exited at start (status " +
                        std::to_string(status) + "):" + tail(log(), 10));
    }
    if (accepts_connections(port_)) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  signal_and_wait(SIGKILL);
  throw BrokerError("the broker did not listen on 127.0.0.1:" + std::to_string(port_) +
                    " within 10 s:" + tail(log(), 10));
}

void BrokerProcess::stop() {
  if (running()) signal_and_wait(SIGTERM);
}

void BrokerProcess::kill() {
  if (running()) signal_and_wait(SIGKILL);
}

bool BrokerProcess::save_database(std::chrono::milliseconds timeout) {
  if (!running()) return false;
  const std::filesystem::path db = options_.work_dir / "persistence" / "mosquitto.db";
  std::error_code ec;
  const auto before = std::filesystem::last_write_time(db, ec);
  const bool existed = !ec;
  // The file's time has the file system's resolution: a save in the same tick as the last one would
  // look unchanged, so wait for the clock to move on first.
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ::kill(pid_, SIGUSR1);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    const auto now = std::filesystem::last_write_time(db, ec);
    if (!ec && (!existed || now > before)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

void BrokerProcess::signal_and_wait(int signal) {
  ::kill(pid_, signal);
  int status = 0;
  while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
  }
  pid_ = -1;
}

std::string BrokerProcess::log() const {
  std::ifstream in(log_);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace interrap::cooperation
