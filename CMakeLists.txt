# gearbench: gear test-bench measurements and worm gear LP model validation.
# Sources are globbed per folder so that each area can grow a file per concept
# without touching this file: src/** -> libgearbench, cli/cmd_*.c -> the command
# table, tests/test_*.c -> one cmocka executable and ctest entry each,
# tests/cli/test_*.sh -> one end-to-end ctest entry each, bench/*.c -> benchmarks.
cmake_minimum_required(VERSION 3.25)
project(gearbench VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 17)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(GB_SANITIZE "build with -fsanitize=address,undefined" OFF)
option(GB_WERROR "treat warnings as errors" ON)
option(GB_FUZZ "build the libFuzzer harnesses (clang only)" OFF)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(GB_WERROR)
  add_compile_options(-Werror)
endif()
if(GB_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_definitions(_GNU_SOURCE GB_VERSION="${PROJECT_VERSION}"
                        GB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
pkg_check_modules(GSL REQUIRED IMPORTED_TARGET gsl)
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)
pkg_check_modules(INIH REQUIRED IMPORTED_TARGET inih)
pkg_check_modules(LAPACKE REQUIRED IMPORTED_TARGET lapacke)
pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)
set(HDF5_PREFER_PARALLEL OFF)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(OpenMP REQUIRED COMPONENTS C)
# libdeflate: the HDF5 reader inflates our own deflate chunks directly (H5Dread_chunk),
# about twice as fast as zlib (HDF5 itself still writes through zlib).
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
# libmatio: MATLAB MAT v4, v5 and v7.3 (its v7.3 goes through the same serial HDF5).
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
# zlib: the MAT reader inflates each compressed variable's header to check it first.
pkg_check_modules(ZLIB REQUIRED IMPORTED_TARGET zlib)
# SUNDIALS' CMake package drags in MPI and Trilinos on Debian; the four serial
# libraries CVODE needs are found directly.
find_path(SUNDIALS_INCLUDE_DIR cvode/cvode.h REQUIRED)
foreach(lib sundials_cvode sundials_nvecserial sundials_sunmatrixdense sundials_sunlinsoldense)
  find_library(${lib}_LIB ${lib} REQUIRED)
  list(APPEND SUNDIALS_LIBS ${${lib}_LIB})
endforeach()

file(GLOB_RECURSE GB_LIB_SOURCES CONFIGURE_DEPENDS src/*.c)
add_library(gearbench STATIC ${GB_LIB_SOURCES})
target_include_directories(gearbench PUBLIC include PRIVATE src ${HDF5_INCLUDE_DIRS} ${SUNDIALS_INCLUDE_DIR})
target_compile_definitions(gearbench PRIVATE ${HDF5_DEFINITIONS})
target_link_libraries(gearbench PUBLIC PkgConfig::FFTW3 PkgConfig::FFTW3F PkgConfig::SNDFILE PkgConfig::GSL
  PkgConfig::JANSSON PkgConfig::INIH PkgConfig::LAPACKE ${HDF5_C_LIBRARIES} ${SUNDIALS_LIBS}
  PkgConfig::LIBDEFLATE PkgConfig::MATIO PkgConfig::ZLIB OpenMP::OpenMP_C m)

# The command-line front end: every cli/*.c but main.c is a static library the
# tests can link; the command table is generated from the cmd_*.c file names.
file(GLOB GB_CMD_SOURCES CONFIGURE_DEPENDS cli/cmd_*.c)
list(SORT GB_CMD_SOURCES)
set(GB_COMMAND_LIST "")
foreach(src ${GB_CMD_SOURCES})
  get_filename_component(stem ${src} NAME_WE)
  string(REGEX REPLACE "^cmd_" "" cmd ${stem})
  string(APPEND GB_COMMAND_LIST "GB_COMMAND(${cmd})\n")
endforeach()
file(CONFIGURE OUTPUT ${PROJECT_BINARY_DIR}/generated/cli_commands.inc CONTENT "${GB_COMMAND_LIST}")
file(GLOB GB_CLI_SOURCES CONFIGURE_DEPENDS cli/*.c)
list(REMOVE_ITEM GB_CLI_SOURCES ${PROJECT_SOURCE_DIR}/cli/main.c)
add_library(gearbench_cli STATIC ${GB_CLI_SOURCES})
target_include_directories(gearbench_cli PUBLIC cli ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(gearbench_cli PUBLIC gearbench)
add_executable(gearbench_exe cli/main.c)
set_target_properties(gearbench_exe PROPERTIES OUTPUT_NAME gearbench)
target_link_libraries(gearbench_exe PRIVATE gearbench_cli)
# The man page, generated from the commands' option tables by the built program
# (`gearbench --man`, docs/cli.md).
add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/gearbench.1
  COMMAND sh -c "\"$1\" --man > \"$2.tmp\" && mv \"$2.tmp\" \"$2\"" sh
          $<TARGET_FILE:gearbench_exe> ${PROJECT_BINARY_DIR}/gearbench.1
  DEPENDS gearbench_exe VERBATIM
  COMMENT "gearbench.1 from the option tables")
add_custom_target(gearbench_man ALL DEPENDS ${PROJECT_BINARY_DIR}/gearbench.1)

enable_testing()
file(GLOB GB_TEST_SUPPORT CONFIGURE_DEPENDS tests/support/*.c)
add_library(gb_test_support STATIC ${GB_TEST_SUPPORT})
target_include_directories(gb_test_support PUBLIC tests/support)
target_include_directories(gb_test_support PUBLIC ${HDF5_INCLUDE_DIRS})
target_link_libraries(gb_test_support PUBLIC gearbench PkgConfig::CMOCKA)
file(GLOB GB_TESTS CONFIGURE_DEPENDS tests/test_*.c)
foreach(src ${GB_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE gb_test_support gearbench_cli)
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  set_tests_properties(${name} PROPERTIES TIMEOUT 300
    ENVIRONMENT "GB_SOURCE_DIR=${PROJECT_SOURCE_DIR};GB_BUILD_DIR=${PROJECT_BINARY_DIR}")
endforeach()
file(GLOB GB_CLI_TESTS CONFIGURE_DEPENDS tests/cli/test_*.sh)
foreach(script ${GB_CLI_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME cli_${name} COMMAND bash ${script} $<TARGET_FILE:gearbench_exe>
           WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  set_tests_properties(cli_${name} PROPERTIES TIMEOUT 600
    ENVIRONMENT "GB_SOURCE_DIR=${PROJECT_SOURCE_DIR};GB_BUILD_DIR=${PROJECT_BINARY_DIR};GEARBENCH=$<TARGET_FILE:gearbench_exe>")
endforeach()

# The fault-injection tier (tests/fault/, docs/robustness.md): an LD_PRELOAD shim built
# for the tests only, and not under the sanitizers (ASan must come first in the preload).
if(NOT GB_SANITIZE)
  add_library(gb_fault_shim SHARED tests/fault/fault_shim.c)
  find_package(Threads REQUIRED)
  target_link_libraries(gb_fault_shim PRIVATE ${CMAKE_DL_LIBS} Threads::Threads)
  file(GLOB GB_FAULT_TESTS CONFIGURE_DEPENDS tests/fault/test_*.sh)
  foreach(script ${GB_FAULT_TESTS})
    get_filename_component(name ${script} NAME_WE)
    add_test(NAME fault_${name} COMMAND bash ${script} $<TARGET_FILE:gearbench_exe>
             WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
    set_tests_properties(fault_${name} PROPERTIES TIMEOUT 600
      ENVIRONMENT "GB_SOURCE_DIR=${PROJECT_SOURCE_DIR};GB_FAULT_SHIM=$<TARGET_FILE:gb_fault_shim>")
  endforeach()
endif()

file(GLOB GB_BENCHES CONFIGURE_DEPENDS bench/bench_*.c)
foreach(src ${GB_BENCHES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE gearbench)
endforeach()

file(GLOB GB_FUZZERS CONFIGURE_DEPENDS fuzz/fuzz_*.c)
if(NOT GB_FUZZ)
  # Every fuzz harness is also built against fuzz/replay.c (any compiler), and its seeds
  # (fuzz/corpus/NAME) and crash files (fuzz/regressions/NAME) are replayed as a test in
  # the ordinary Release and ASan suites (docs/fuzzing.md).
  foreach(src ${GB_FUZZERS})
    get_filename_component(name ${src} NAME_WE)
    string(REGEX REPLACE "^fuzz_" "" stem ${name})
    add_executable(replay_${name} ${src} fuzz/replay.c)
    target_include_directories(replay_${name} PRIVATE ${HDF5_INCLUDE_DIRS} src)
    target_link_libraries(replay_${name} PRIVATE gearbench)
    add_test(NAME fuzz_replay_${stem} COMMAND replay_${name}
             ${PROJECT_SOURCE_DIR}/fuzz/corpus/${stem} ${PROJECT_SOURCE_DIR}/fuzz/regressions/${stem}
             WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
    set_tests_properties(fuzz_replay_${stem} PROPERTIES TIMEOUT 300
      ENVIRONMENT "ASAN_OPTIONS=allocator_may_return_null=1;LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/fuzz/lsan_hdf5.supp")
  endforeach()
endif()
if(CMAKE_C_COMPILER_ID STREQUAL "Clang" AND GB_FUZZ)
  # libFuzzer needs coverage from the library, not only from the harness.
  target_compile_options(gearbench PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
  add_custom_target(fuzzers)   # the harnesses only: `make test`'s fuzz tier builds this
  foreach(src ${GB_FUZZERS})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    add_dependencies(fuzzers ${name})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_include_directories(${name} PRIVATE ${HDF5_INCLUDE_DIRS} src)
    target_link_libraries(${name} PRIVATE gearbench)
  endforeach()
endif()
