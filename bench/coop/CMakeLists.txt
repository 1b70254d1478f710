add_executable(coop_bench coop_bench.cpp)
target_link_libraries(coop_bench PRIVATE interrap::cooperation benchmark::benchmark)
# Through a real mosquitto the program starts itself from cooperation/mqtt/broker/ (docs/distribution.md).
add_executable(mqtt_bench mqtt_bench.cpp)
target_link_libraries(mqtt_bench PRIVATE interrap::mqtt benchmark::benchmark)
target_compile_definitions(mqtt_bench PRIVATE INTERRAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
