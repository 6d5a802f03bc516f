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
# GB_VERSION for the library's own messages; the source tree's path is NOT compiled into
# the library (the shipped data is found at run time: gearbench/data.h), only into the
# tests' support code and the benchmarks, for their fixtures.
add_compile_definitions(_GNU_SOURCE GB_VERSION="${PROJECT_VERSION}")
include(GNUInstallDirs)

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

# libgearbench (docs/library.md): one set of objects, position-independent and with only
# the GB_API functions visible, linked twice: libgearbench.so (target gearbench_shared,
# soname libgearbench.so.0, exported gearbench::gearbench) and libgearbench.a (target
# gearbench, which the CLI, the tests and the benchmarks link: they also call internal
# functions). PIC costs the static library nothing measurable (docs/library.md, "Build").
set(GB_SOVERSION 0)
set(GB_INSTALL_PKGDATADIR ${CMAKE_INSTALL_DATADIR}/gearbench)
set(GB_INSTALL_FULL_PKGDATADIR ${CMAKE_INSTALL_FULL_DATADIR}/gearbench)
file(RELATIVE_PATH GB_DATADIR_FROM_LIBDIR ${CMAKE_INSTALL_FULL_LIBDIR} ${GB_INSTALL_FULL_PKGDATADIR})
file(RELATIVE_PATH GB_DATADIR_FROM_BINDIR ${CMAKE_INSTALL_FULL_BINDIR} ${GB_INSTALL_FULL_PKGDATADIR})
configure_file(cmake/version.h.in ${PROJECT_BINARY_DIR}/include/gearbench/version.h @ONLY)
configure_file(cmake/gb_install_dirs.h.in ${PROJECT_BINARY_DIR}/generated/lib/gb_install_dirs.h @ONLY)
# The build tree's data folder, where gb_data_dir's relative rule looks beside the built
# library and executables (build/share/gearbench -> datasets/).
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/share)
file(CREATE_LINK ${PROJECT_SOURCE_DIR}/datasets ${PROJECT_BINARY_DIR}/share/gearbench SYMBOLIC)

file(GLOB_RECURSE GB_LIB_SOURCES CONFIGURE_DEPENDS src/*.c)
file(GLOB GB_PUBLIC_HEADERS CONFIGURE_DEPENDS include/gearbench/*.h)
list(APPEND GB_PUBLIC_HEADERS ${PROJECT_BINARY_DIR}/include/gearbench/version.h)
set(GB_PRIVATE_DEPS PkgConfig::FFTW3 PkgConfig::FFTW3F PkgConfig::SNDFILE PkgConfig::INIH
  PkgConfig::LAPACKE ${HDF5_C_LIBRARIES} ${SUNDIALS_LIBS} PkgConfig::LIBDEFLATE PkgConfig::MATIO
  PkgConfig::ZLIB OpenMP::OpenMP_C ${CMAKE_DL_LIBS} m)
# public: insights.h, output.h and validate.h hand out jansson's json_t
set(GB_PUBLIC_DEPS PkgConfig::JANSSON)

add_library(gearbench_objects OBJECT ${GB_LIB_SOURCES})
set_target_properties(gearbench_objects PROPERTIES POSITION_INDEPENDENT_CODE ON
  C_VISIBILITY_PRESET hidden)
target_include_directories(gearbench_objects
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  PRIVATE src ${PROJECT_BINARY_DIR}/generated/lib ${HDF5_INCLUDE_DIRS} ${SUNDIALS_INCLUDE_DIR})
target_compile_definitions(gearbench_objects PRIVATE ${HDF5_DEFINITIONS})
target_link_libraries(gearbench_objects PUBLIC ${GB_PUBLIC_DEPS} PRIVATE ${GB_PRIVATE_DEPS})

add_library(gearbench STATIC $<TARGET_OBJECTS:gearbench_objects>)
add_library(gearbench_shared SHARED $<TARGET_OBJECTS:gearbench_objects>)
set_target_properties(gearbench PROPERTIES EXPORT_NAME gearbench_static)
set_target_properties(gearbench_shared PROPERTIES OUTPUT_NAME gearbench EXPORT_NAME gearbench
  VERSION ${PROJECT_VERSION} SOVERSION ${GB_SOVERSION})
# every symbol the library uses must come from a library it names (not with the
# sanitizers: their run time comes with the executable)
if(NOT GB_SANITIZE AND NOT GB_FUZZ)
  target_link_options(gearbench_shared PRIVATE LINKER:--no-undefined)
endif()
target_link_options(gearbench_shared PRIVATE
  LINKER:--version-script=${PROJECT_SOURCE_DIR}/cmake/libgearbench.map)
set_property(TARGET gearbench_shared APPEND PROPERTY LINK_DEPENDS ${PROJECT_SOURCE_DIR}/cmake/libgearbench.map)
foreach(lib gearbench gearbench_shared)
  target_include_directories(${lib} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${lib} PUBLIC ${GB_PUBLIC_DEPS} PRIVATE ${GB_PRIVATE_DEPS})
endforeach()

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

enable_testing()
file(GLOB GB_TEST_SUPPORT CONFIGURE_DEPENDS tests/support/*.c)
add_library(gb_test_support STATIC ${GB_TEST_SUPPORT})
target_include_directories(gb_test_support PUBLIC tests/support)
target_include_directories(gb_test_support PUBLIC ${HDF5_INCLUDE_DIRS})
target_compile_definitions(gb_test_support PRIVATE GB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# GSL: only tests use it (test_edges, test_model_modes: independent reference computations)
target_link_libraries(gb_test_support PUBLIC gearbench PkgConfig::CMOCKA PkgConfig::GSL)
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
  target_compile_definitions(${name} PRIVATE GB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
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
  target_compile_options(gearbench_objects PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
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

# ---- install (docs/library.md, "Installing"); keep this section last: it installs the
# man page when the CLI's gearbench_man target exists. `make install PREFIX=DIR` runs
# `cmake --install`; the tree is relocatable (the .pc file is written at install time
# for the prefix installed to, the CMake package and the data lookup are relative).
include(CMakePackageConfigHelpers)
set(GB_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/gearbench)
install(TARGETS gearbench_shared EXPORT gearbenchTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS gearbench EXPORT gearbenchStaticTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES ${GB_PUBLIC_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/gearbench)
install(EXPORT gearbenchTargets NAMESPACE gearbench:: DESTINATION ${GB_INSTALL_CMAKEDIR})
install(EXPORT gearbenchStaticTargets NAMESPACE gearbench:: DESTINATION ${GB_INSTALL_CMAKEDIR})
configure_package_config_file(cmake/gearbenchConfig.cmake.in
  ${PROJECT_BINARY_DIR}/cmake/gearbenchConfig.cmake INSTALL_DESTINATION ${GB_INSTALL_CMAKEDIR})
# 0.x: a new minor version may break the interface (docs/library.md, "Versioning")
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cmake/gearbenchConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cmake/gearbenchConfig.cmake
  ${PROJECT_BINARY_DIR}/cmake/gearbenchConfigVersion.cmake DESTINATION ${GB_INSTALL_CMAKEDIR})
# gearbench.pc: everything but the prefix now, the prefix at install time (cmake --install
# --prefix may differ from the configured one).
set(GB_PC_PREFIX "@GB_PC_PREFIX@")
set(GB_PC_REQUIRES_PRIVATE "fftw3 fftw3f sndfile inih lapacke libdeflate matio zlib")
pkg_check_modules(GB_PC_HDF5 QUIET hdf5-serial)   # Debian's name for the serial HDF5
if(GB_PC_HDF5_FOUND)
  string(APPEND GB_PC_REQUIRES_PRIVATE " hdf5-serial")
  set(GB_PC_FILES ${SUNDIALS_LIBS})
else()
  set(GB_PC_FILES ${HDF5_C_LIBRARIES} ${SUNDIALS_LIBS})
endif()
set(GB_PC_LIBS_PRIVATE "")
foreach(file ${GB_PC_FILES})
  get_filename_component(dir ${file} DIRECTORY)
  get_filename_component(name ${file} NAME_WE)
  string(REGEX REPLACE "^lib" "" name ${name})
  if(NOT dir IN_LIST CMAKE_C_IMPLICIT_LINK_DIRECTORIES AND NOT "-L${dir}" IN_LIST GB_PC_LIBS_PRIVATE)
    list(APPEND GB_PC_LIBS_PRIVATE "-L${dir}")
  endif()
  list(APPEND GB_PC_LIBS_PRIVATE "-l${name}")
endforeach()
foreach(lib ${CMAKE_DL_LIBS} m)
  list(APPEND GB_PC_LIBS_PRIVATE "-l${lib}")
endforeach()
list(APPEND GB_PC_LIBS_PRIVATE ${OpenMP_C_FLAGS})
list(JOIN GB_PC_LIBS_PRIVATE " " GB_PC_LIBS_PRIVATE)
configure_file(cmake/gearbench.pc.in ${PROJECT_BINARY_DIR}/cmake/gearbench.pc.in @ONLY)
install(CODE "
  set(GB_PC_PREFIX \"\${CMAKE_INSTALL_PREFIX}\")
  configure_file(\"${PROJECT_BINARY_DIR}/cmake/gearbench.pc.in\"
                 \"${PROJECT_BINARY_DIR}/cmake/gearbench.pc\" @ONLY)")
install(FILES ${PROJECT_BINARY_DIR}/cmake/gearbench.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
# The CLI links libgearbench.a (docs/library.md, "Installing": the benchmarks' figures and
# its internal calls), so it needs no RPATH and runs wherever it is copied.
install(TARGETS gearbench_exe RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY datasets/ DESTINATION ${GB_INSTALL_PKGDATADIR})
if(TARGET gearbench_man)
  add_custom_target(gearbench_man_all ALL)
  add_dependencies(gearbench_man_all gearbench_man)
  install(FILES ${PROJECT_BINARY_DIR}/gearbench.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
endif()

# The install tier: the current build installed into a temporary prefix, an outside
# program built against it with pkg-config and with find_package, the exported symbols
# checked against the headers (tests/install/test_install.sh). Not under the sanitizers.
if(NOT GB_SANITIZE AND NOT GB_FUZZ)
  add_test(NAME install_test_install
    COMMAND bash ${PROJECT_SOURCE_DIR}/tests/install/test_install.sh ${PROJECT_BINARY_DIR}
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  set_tests_properties(install_test_install PROPERTIES TIMEOUT 300
    ENVIRONMENT "GB_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()
