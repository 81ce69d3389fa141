cmake_minimum_required(VERSION 3.20)
# C is needed: PCL pulls VTK, whose MPI target requires the C language.
project(mspipe VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(MSPIPE_BUILD_TESTS "Build the tests" ON)
option(MSPIPE_BUILD_BENCH "Build the benchmarks" ON)
set(MSPIPE_SANITIZE "" CACHE STRING "Sanitizers to enable, e.g. address,undefined")
# libFuzzer harnesses (fuzz/, scripts/fuzz.sh): clang only; builds target mspipe_fuzz.
option(MSPIPE_FUZZ "Build the libFuzzer harnesses (clang)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

if(MSPIPE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "MSPIPE_FUZZ needs clang (CXX=clang++ CC=clang), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  if(NOT MSPIPE_SANITIZE)
    set(MSPIPE_SANITIZE address,undefined)
  endif()
  # Coverage feedback in everything compiled (the core, the readers); a sanitizer report aborts the input.
  add_compile_options(-fsanitize=fuzzer-no-link -fno-sanitize-recover=all)
endif()
if(MSPIPE_SANITIZE)
  add_compile_options(-fsanitize=${MSPIPE_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${MSPIPE_SANITIZE})
  # Under AddressSanitizer Eigen stops trusting malloc's 16-byte alignment and
  # stores its own offset before each block (handmade_aligned_malloc), while
  # Debian's PCL and Ceres, built without it, allocate with plain malloc: a
  # block allocated there and freed here reads that offset out of bounds. Both
  # sides must agree, and glibc's (and ASan's) malloc is 16-byte aligned on
  # 64-bit Linux, which is all Eigen's SSE alignment needs.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

include(GNUInstallDirs)
# The same relative layout in the build tree and the install tree, so the
# executable finds its plugins in ../lib/mspipe/plugins either way.
set(MSPIPE_PLUGIN_SUBDIR lib/mspipe/plugins)  # relative to the executable's parent folder
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR})
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR})
set(MSPIPE_PLUGIN_OUTPUT_DIR ${CMAKE_BINARY_DIR}/${MSPIPE_PLUGIN_SUBDIR})
# Installed binaries find the core library relative to themselves.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(yaml-cpp REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS filesystem)
find_package(Threads REQUIRED)
find_package(PCL 1.10 QUIET COMPONENTS common io)

set(MSPIPE_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(mspipe_plugin)

if(MSPIPE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # Helpers shared by the test targets (tests/support: scratch folders).
  add_library(mspipe_test_support INTERFACE)
  target_include_directories(mspipe_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/tests/support)
endif()

add_subdirectory(core)
if(MSPIPE_SANITIZE MATCHES "address|thread")
  # The runtime's default options and the suppressions of third-party leaks,
  # linked into every target made after this line (cmake/sanitizer_defaults.cpp
  # says why); after the core, whose exported target must not carry it.
  add_library(mspipe_sanitizer_defaults OBJECT cmake/sanitizer_defaults.cpp)
  link_libraries(mspipe_sanitizer_defaults)
endif()
add_subdirectory(cli)
add_subdirectory(plugins)
add_subdirectory(fuzz)  # libFuzzer harnesses (MSPIPE_FUZZ) or their replay in CTest
if(MSPIPE_BUILD_TESTS)
  add_subdirectory(tests)  # before core/tests: it defines the test stages
  add_subdirectory(core/tests)
endif()
if(MSPIPE_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# --- install: headers, core library, plugins, CMake package -----------------
include(CMakePackageConfigHelpers)
# The canned pipelines, which find the installed models as ${MSPIPE_DATA}/models/...
install(DIRECTORY pipelines/ DESTINATION ${CMAKE_INSTALL_DATADIR}/mspipe/pipelines)
install(EXPORT mspipeTargets NAMESPACE mspipe:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mspipe)
configure_package_config_file(cmake/mspipeConfig.cmake.in
  ${CMAKE_BINARY_DIR}/mspipeConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mspipe)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/mspipeConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/mspipeConfig.cmake ${CMAKE_BINARY_DIR}/mspipeConfigVersion.cmake
  cmake/mspipe_plugin.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mspipe)
