# interrap::remote: the fleet in processes (docs/distribution.md): the world process serves each agent's
# WIF over the MQTT broker, an agent process runs one agent against it. Not installed, as interrap::mqtt.
add_library(interrap_remote protocol.cpp mailbox.cpp world_server.cpp agent_process.cpp)
add_library(interrap::remote ALIAS interrap_remote)
target_include_directories(interrap_remote PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(interrap_remote PUBLIC interrap::domains interrap::mqtt)
target_compile_features(interrap_remote PUBLIC cxx_std_20)
