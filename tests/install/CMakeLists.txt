# The outside program as another project would build it against an installed gearbench
# (tests/install/test_install.sh configures this with CMAKE_PREFIX_PATH = the prefix).
# GB_LINK=static links gearbench::gearbench_static (find_package's static component).
cmake_minimum_required(VERSION 3.16)
project(gearbench_outside LANGUAGES C)
set(GB_LINK shared CACHE STRING "shared or static")
if(GB_LINK STREQUAL "static")
  find_package(gearbench 0.1 REQUIRED COMPONENTS static)
  set(lib gearbench::gearbench_static)
else()
  find_package(gearbench 0.1 REQUIRED)
  set(lib gearbench::gearbench)
endif()
add_executable(outside outside.c)
target_link_libraries(outside PRIVATE ${lib} m)
message(STATUS "gearbench ${gearbench_VERSION}: ${lib}, data in ${gearbench_DATA_DIR}")
