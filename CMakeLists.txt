cmake_minimum_required(VERSION 3.25)
project(spoutdem VERSION 0.1.0 LANGUAGES C CXX)

# Build options ----------------------------------------------------------------------------------
option(SPOUTDEM_WERROR "Treat compiler warnings as errors (on in the test build)" OFF)
set(SPOUTDEM_SANITIZE "" CACHE STRING "Sanitizers for a test build, e.g. address,undefined")
option(SPOUTDEM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SPOUTDEM_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(SPOUTDEM_ASSERTS "Keep SPOUTDEM_ASSERT invariant checks (cheap, off the hot paths)" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
# Programmer errors are assertions (SPOUTDEM_ASSERT, core/error.hpp) that stay on where tests run:
# SPOUTDEM_ASSERTS.
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g")
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

# Dependencies (all from Debian's archive; tools/setup.sh installs them) -------------------------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
# Eigen's own OpenMP products would split sums by the runtime's team size: keep Eigen serial so
# that results depend only on numerics.threads (core/parallel.hpp).
add_compile_definitions(EIGEN_DONT_PARALLELIZE)

add_library(spoutdem_warnings INTERFACE)
target_compile_options(spoutdem_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
  -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Wunused -Woverloaded-virtual
  -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough
  -Wno-missing-field-initializers)  # designated initialisers rely on member defaults
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  # GCC 12 reports false -Wrestrict/-Warray-bounds in libstdc++'s std::string at -O3 (GCC PR 105329,
  # PR 105651); they are not about our code.
  target_compile_options(spoutdem_warnings INTERFACE -Wno-restrict -Wno-array-bounds -Wno-stringop-overflow)
endif()
if(SPOUTDEM_WERROR)
  target_compile_options(spoutdem_warnings INTERFACE -Werror)
endif()
if(SPOUTDEM_ASSERTS)
  add_compile_definitions(SPOUTDEM_ENABLE_ASSERTS)
endif()
if(SPOUTDEM_SANITIZE)
  add_compile_options(-fsanitize=${SPOUTDEM_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${SPOUTDEM_SANITIZE})
endif()

# One static library per module (docs/modules.md); the link line enforces the layering. ---------
# Every header belongs to its module's library: the public ones (include/spoutdem/<module>/) are
# the target's HEADERS file set, reached through a folder of the build tree that holds only a link
# to them (module_include/<module>/spoutdem/<module>), so a module or test can include a header,
# a header-only one too, only of a module it links; the private ones (src/<module>/*.hpp) are
# the target's private sources.
function(spoutdem_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(spoutdem_${name} STATIC ${M_SOURCES})
  add_library(spoutdem::${name} ALIAS spoutdem_${name})
  set(public_dir ${PROJECT_SOURCE_DIR}/include/spoutdem/${name})
  set(root ${PROJECT_BINARY_DIR}/module_include/${name})
  file(MAKE_DIRECTORY ${root}/spoutdem)
  if(IS_DIRECTORY ${public_dir})
    file(CREATE_LINK ${public_dir} ${root}/spoutdem/${name} SYMBOLIC)
    file(GLOB headers RELATIVE ${public_dir} CONFIGURE_DEPENDS ${public_dir}/*.hpp)
    list(TRANSFORM headers PREPEND ${root}/spoutdem/${name}/)
    target_sources(spoutdem_${name} PUBLIC FILE_SET HEADERS BASE_DIRS ${root} FILES ${headers})
  else()
    target_include_directories(spoutdem_${name} PUBLIC ${root})
  endif()
  file(GLOB private_headers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.hpp)
  target_sources(spoutdem_${name} PRIVATE ${private_headers})
  target_link_libraries(spoutdem_${name} PUBLIC ${M_DEPS} PRIVATE spoutdem_warnings ${M_PRIVATE_DEPS})
endfunction()

add_subdirectory(src)

if(SPOUTDEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SPOUTDEM_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(tools/bench)
endif()
