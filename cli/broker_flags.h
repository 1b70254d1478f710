#pragma once
// What `interrap world` and `interrap agent` share to reach the broker: --broker URL and the password
// of the process's MQTT user, which comes from the environment, never from a flag (a flag shows in ps).

#include <optional>
#include <string>
#include <string_view>

#include "cooperation/mqtt/mqtt_transport.h"

namespace interrap::cli {

/// The environment variable that holds the password of the process's MQTT user.
inline constexpr const char* kBrokerPasswordVariable = "INTERRAP_BROKER_PASSWORD";

/// The transport options for `--broker URL` (mqtt://HOST:PORT or HOST:PORT) and the user `user`, the
/// password from kBrokerPasswordVariable; nullopt with `error` set when either is unusable.
std::optional<cooperation::MqttOptions> broker_options(std::string_view url, const std::string& user,
                                                       std::string& error);

}  // namespace interrap::cli
