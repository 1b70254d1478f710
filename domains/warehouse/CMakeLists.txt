# The warehouse application's library: movingai map and scenario readers, the MAPF solution validator
# and LaCAM3's result format. It uses only the toolkit's public headers. Headers are included as
# "warehouse/...", the same path from the source tree as from an installed toolkit.
interrap_add_layer(warehouse SOURCES movingai.cpp validator.cpp lacam_result.cpp DEPENDS interrap::kb)
target_include_directories(interrap_warehouse PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/domains>)
