# interrap::mqtt: the cooperation layer's Transport over an MQTT 5 broker (mosquitto 2.0), through
# libmosquitto (docs/distribution.md). Not part of the installed package yet: it would make every
# consumer of interrap::cooperation find libmosquitto too.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  # GLOBAL: the tests and benchmarks call libmosquitto directly too.
  pkg_check_modules(MOSQUITTO QUIET IMPORTED_TARGET GLOBAL libmosquitto>=2.0)
endif()
if(NOT MOSQUITTO_FOUND)
  message(FATAL_ERROR "interrap needs libmosquitto 2.0: install the Debian packages 'libmosquitto-dev' and "
                      "'pkg-config' (apt-get install libmosquitto-dev pkg-config), or run "
                      "'bash scripts/quickstart.sh test' which installs every missing package")
endif()
find_package(Threads REQUIRED)

add_library(interrap_mqtt mqtt_transport.cpp fragments.cpp broker_process.cpp)
add_library(interrap::mqtt ALIAS interrap_mqtt)
target_include_directories(interrap_mqtt PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(interrap_mqtt PUBLIC interrap::cooperation PRIVATE PkgConfig::MOSQUITTO Threads::Threads)
target_compile_features(interrap_mqtt PUBLIC cxx_std_20)
