#include "cli/broker_flags.h"

#include <charconv>
#include <cstdlib>

namespace interrap::cli {

std::optional<cooperation::MqttOptions> broker_options(std::string_view url, const std::string& user,
                                                       std::string& error) {
  std::string_view rest = url;
  if (rest.starts_with("mqtt://")) rest.remove_prefix(7);
  const std::size_t colon = rest.rfind(':');
  int port = 0;
  const std::string_view digits =
      colon == std::string_view::npos ? std::string_view() : rest.substr(colon + 1);
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), port);
  if (colon == 0 || colon == std::string_view::npos || digits.empty() || ec != std::errc() ||
      end != digits.data() + digits.size() || port < 1 || port > 65535) {
    error = "--broker: expected mqtt://HOST:PORT or HOST:PORT with a port 1..65535, found '" +
            std::string(url) + "'";
    return std::nullopt;
  }
  const char* password = std::getenv(kBrokerPasswordVariable);
  if (password == nullptr || *password == '\0') {
    error = std::string("the password of MQTT user ") + user + " must be in the environment variable " +
            kBrokerPasswordVariable;
    return std::nullopt;
  }
  cooperation::MqttOptions options;
  options.host = std::string(rest.substr(0, colon));
  options.port = port;
  options.password = [secret = std::string(password)](std::string_view) { return secret; };
  return options;
}

}  // namespace interrap::cli
