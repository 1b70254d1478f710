add_executable(mapf_bench mapf_bench.cpp)
target_link_libraries(mapf_bench PRIVATE interrap::warehouse benchmark::benchmark)
target_compile_definitions(mapf_bench PRIVATE INTERRAP_DATA_DIR="${INTERRAP_DATA_DIR}")
