# libFuzzer harnesses, one per parser a user's file reaches (docs/reliability.md). Built only with
# -DINTERRAP_FUZZ=ON and clang, which also instruments every library (top-level CMakeLists.txt); run them
# with `bash scripts/quickstart.sh fuzz`.

# The harnesses this configuration builds, one `NAME MAX_LEN` per line, for scripts/quickstart.sh.
set(harness_list ${CMAKE_CURRENT_BINARY_DIR}/harnesses.txt)
file(WRITE ${harness_list} "")
add_custom_target(interrap_fuzzers)

# interrap_add_fuzzer(NAME MAX_LEN bytes LIBS...): the executable NAME_fuzzer from NAME_fuzzer.cpp, with
# libFuzzer's main. Its seed corpus is fuzz/corpus/NAME/, its dictionary fuzz/NAME.dict, and MAX_LEN the
# -max_len it runs with: room for the largest seed, so mutations can grow a realistic file.
function(interrap_add_fuzzer name)
  cmake_parse_arguments(ARG "" "MAX_LEN" "LIBS" ${ARGN})
  add_executable(${name}_fuzzer ${name}_fuzzer.cpp)
  target_link_libraries(${name}_fuzzer PRIVATE ${ARG_LIBS})
  target_compile_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_compile_definitions(${name}_fuzzer PRIVATE INTERRAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(interrap_fuzzers ${name}_fuzzer)
  file(APPEND ${harness_list} "${name} ${ARG_MAX_LEN}\n")
endfunction()

interrap_add_fuzzer(kb_formula MAX_LEN 4096 LIBS interrap::kb)
interrap_add_fuzzer(pattern MAX_LEN 16384 LIBS interrap::reactor interrap::domains)
interrap_add_fuzzer(scenario MAX_LEN 16384 LIBS interrap::domains)
if(TARGET interrap_planner)
  interrap_add_fuzzer(hddl_domain MAX_LEN 16384 LIBS interrap::planner)
  interrap_add_fuzzer(hddl_problem MAX_LEN 8192 LIBS interrap::planner)
  interrap_add_fuzzer(ipc_plan MAX_LEN 8192 LIBS interrap::planner)
  # What an MqttTransport reads from the network (cooperation/mqtt/).
  interrap_add_fuzzer(message MAX_LEN 8192 LIBS interrap::cooperation)
  # What a world process and an agent process read from each other (domains/remote/).
  interrap_add_fuzzer(protocol MAX_LEN 8192 LIBS interrap::remote)
endif()
