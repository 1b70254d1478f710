#!/usr/bin/env bash
# The README's two quick-start commands, and what CI runs on top of them.
#
#   bash scripts/quickstart.sh run [ARGS...]   install what is missing, build Release, run `interrap ARGS`
#   bash scripts/quickstart.sh test            install what is missing, build Release, run every test
#   bash scripts/quickstart.sh sanitize        the same test suite under AddressSanitizer + UBSan
#   bash scripts/quickstart.sh tsan            the tests labelled `tsan` (agents and term collections on
#                                              several threads) under ThreadSanitizer, built with clang
#   bash scripts/quickstart.sh fuzz            build the libFuzzer harnesses with clang and run each one for
#                                              INTERRAP_FUZZ_SECONDS (default 60) on its corpus
#
# Every step is idempotent: packages already present are not touched and the build is incremental.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
jobs=${INTERRAP_JOBS:-$(nproc)}

# The Debian 12 packages the build needs. mosquitto is the MQTT broker the MQTT tests and benchmarks
# start on a free loopback port (cooperation/mqtt/, docs/distribution.md). libompl-dev links Boost serialization, filesystem and system
# through its CMake config without depending on their -dev packages, hence the three boost entries.
packages=(
  build-essential cmake ninja-build pkg-config
  libompl-dev libboost-serialization-dev libboost-filesystem-dev libboost-system-dev
  libfcl-dev libccd-dev libeigen3-dev libnlopt-cxx-dev libbox2d-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libfmt-dev
  libmosquitto-dev mosquitto
)
# What the test mode needs on top: a headless browser for the replay page's test (cli_browser_test,
# which skips without it).
test_packages=(chromium)
# What the fuzz mode needs on top: clang and its runtime libraries (libFuzzer, ASan, UBSan).
fuzz_packages=(clang libclang-rt-14-dev)

install_packages() {
  local missing=()
  for p in "$@"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
      missing+=("$p")
    fi
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "installing: ${missing[*]}" >&2
  local sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

# configure_and_build DIR TARGET [CMAKE ARGS...]: TARGET "all" builds everything.
configure_and_build() {
  local dir=$1 target=$2
  shift 2
  cmake -S "$here" -B "$dir" -G Ninja "$@" >/dev/null
  cmake --build "$dir" -j "$jobs" --target "$target"
}

mode=${1:-run}
[ $# -gt 0 ] && shift
case "$mode" in
  run)
    install_packages "${packages[@]}"
    # Only the executable: the tests and benchmarks are built by the test mode.
    configure_and_build "$here/build/release" interrap -DCMAKE_BUILD_TYPE=Release
    exec "$here/build/release/cli/interrap" "$@"
    ;;
  test)
    install_packages "${packages[@]}" "${test_packages[@]}"
    configure_and_build "$here/build/release" all -DCMAKE_BUILD_TYPE=Release
    ctest --test-dir "$here/build/release" --output-on-failure -j "$jobs" -LE soak "$@"
    ;;
  soak)
    # The soak run (docs/reliability.md): 10,000 simulated seconds per world with faults, memory flat.
    install_packages "${packages[@]}" "${test_packages[@]}"
    configure_and_build "$here/build/release" all -DCMAKE_BUILD_TYPE=Release
    ctest --test-dir "$here/build/release" --output-on-failure -L soak "$@"
    ;;
  sanitize)
    install_packages "${packages[@]}"
    configure_and_build "$here/build/sanitize" all -DCMAKE_BUILD_TYPE=RelWithDebInfo -DINTERRAP_SANITIZE=ON \
      -DINTERRAP_BUILD_BENCHMARKS=OFF
    ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1 \
      UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
      ctest --test-dir "$here/build/sanitize" --output-on-failure -j "$jobs" -LE soak "$@"
    ;;
  tsan)
    # docs/knowledge-base.md, "Threads". Only the labelled tests are built: the rest is single-threaded.
    install_packages "${packages[@]}" "${fuzz_packages[@]}"
    tsan_dir="$here/build/tsan"
    cmake -S "$here" -B "$tsan_dir" -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DINTERRAP_TSAN=ON -DINTERRAP_BUILD_BENCHMARKS=OFF >/dev/null
    cmake --build "$tsan_dir" -j "$jobs" --target kb_term_ownership_test threaded_agents_test mapf_threads_test synchronous_step_test
    # tests/tsan.supp: a report inside OMPL, which Debian builds without ThreadSanitizer (the file says why).
    TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1:suppressions="$here/tests/tsan.supp" \
      ctest --test-dir "$tsan_dir" --output-on-failure -j "$jobs" -L tsan "$@"
    ;;
  fuzz)
    # docs/reliability.md. Each harness runs on a working copy of its corpus in build/fuzz/corpus/NAME,
    # seeded from fuzz/corpus/NAME and kept between runs so coverage accumulates; any crash, leak,
    # sanitizer report, timeout or memory blow-up fails the mode, with the input in build/fuzz/artifacts.
    install_packages "${packages[@]}" "${fuzz_packages[@]}"
    fuzz_dir="$here/build/fuzz"
    cmake -S "$here" -B "$fuzz_dir" -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DINTERRAP_FUZZ=ON -DINTERRAP_BUILD_TESTS=OFF -DINTERRAP_BUILD_BENCHMARKS=OFF >/dev/null
    cmake --build "$fuzz_dir" -j "$jobs" --target interrap_fuzzers
    seconds=${INTERRAP_FUZZ_SECONDS:-60}
    failed=()
    # fuzz/harnesses.txt: `NAME MAX_LEN` for each harness this configuration built (fuzz/CMakeLists.txt).
    while read -r name max_len; do
      corpus="$fuzz_dir/corpus/$name"
      artifacts="$fuzz_dir/artifacts/$name"
      log="$fuzz_dir/logs/$name.log"
      mkdir -p "$corpus" "$artifacts" "$(dirname "$log")"
      for seed in "$here/fuzz/corpus/$name/"*; do
        [ -e "$corpus/$(basename "$seed")" ] || cp "$seed" "$corpus/"
      done
      echo "fuzzing $name for ${seconds}s (log: $log)" >&2
      status=0
      "$fuzz_dir/fuzz/${name}_fuzzer" -max_total_time="$seconds" -max_len="$max_len" -timeout=10 \
        -rss_limit_mb=2048 -dict="$here/fuzz/$name.dict" -artifact_prefix="$artifacts/" \
        -print_final_stats=1 "$corpus" </dev/null >"$log" 2>&1 || status=$?
      execs=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log")
      # libFuzzer's final line: `#RUNS<tab>DONE cov: .. corp: UNITS/SIZE ...`, the corpus it kept in memory.
      kept=$(sed -n 's/.*DONE .* corp: \([^ ]*\) .*/\1/p' "$log" | tail -n 1)
      files=$(find "$corpus" -type f | wc -l)
      if [ "$status" -ne 0 ]; then
        failed+=("$name")
        tail -n 60 "$log" >&2
        echo "fuzz $name: FAILED (exit $status); the input is in $artifacts" >&2
      else
        echo "fuzz $name: ${execs:-?} exec/s, corpus ${kept:-?} (units/size), $files files in $corpus"
      fi
    done <"$fuzz_dir/fuzz/harnesses.txt"
    total=$(wc -l <"$fuzz_dir/fuzz/harnesses.txt")
    echo "fuzz: $((total - ${#failed[@]})) passed, ${#failed[@]} failed"
    [ ${#failed[@]} -eq 0 ]
    ;;
  *)
    echo "usage: bash scripts/quickstart.sh run|test|soak|sanitize|tsan|fuzz [ARGS...]" >&2
    exit 2
    ;;
esac
