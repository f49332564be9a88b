# Every C++ file the repository tracks is formatted as .clang-format says (clang-format, the
# Debian package tools/setup.sh installs): a diff fails the test and names the files.
#
# Usage: cmake -DROOT=<repository root> -DCLANG_FORMAT=<clang-format> -P tests/repo/format.cmake
# Searches the files git tracks; without git (an exported tree) every .cpp/.hpp under src,
# include, tests and tools.
cmake_minimum_required(VERSION 3.25)

if(NOT DEFINED ROOT OR NOT IS_DIRECTORY "${ROOT}")
  message(FATAL_ERROR "format: pass the repository root as -DROOT=<dir>")
endif()
if(NOT DEFINED CLANG_FORMAT OR NOT EXISTS "${CLANG_FORMAT}")
  message(FATAL_ERROR "format: clang-format not found (tools/setup.sh installs it)")
endif()

set(files "")
find_program(GIT_EXECUTABLE git)
if(GIT_EXECUTABLE)
  execute_process(COMMAND "${GIT_EXECUTABLE}" -C "${ROOT}" ls-files "*.cpp" "*.hpp"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_QUIET)
  if(rc EQUAL 0)
    string(REPLACE "\n" ";" files "${out}")
    list(FILTER files EXCLUDE REGEX "^$")
    list(TRANSFORM files PREPEND "${ROOT}/")
  endif()
endif()
if(NOT files)
  file(GLOB_RECURSE files "${ROOT}/src/*.cpp" "${ROOT}/src/*.hpp" "${ROOT}/include/*.hpp"
       "${ROOT}/tests/*.cpp" "${ROOT}/tests/*.hpp" "${ROOT}/tools/*.cpp" "${ROOT}/tools/*.hpp")
endif()
list(LENGTH files n)
if(n EQUAL 0)
  message(FATAL_ERROR "format: no C++ files found under ${ROOT}")
endif()

# One clang-format for all the files; each unformatted one is named in its diagnostics
# ("FILE:LINE:COL: error: code should be clang-formatted").
execute_process(COMMAND "${CLANG_FORMAT}" --style=file --dry-run -Werror ${files}
                WORKING_DIRECTORY "${ROOT}" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  string(REGEX MATCHALL "[^\n:]+:[0-9]+:[0-9]+: error" hits "${err}")
  set(bad "")
  foreach(h IN LISTS hits)
    string(REGEX REPLACE ":[0-9]+:[0-9]+: error$" "" f "${h}")
    file(RELATIVE_PATH rel "${ROOT}" "${f}")
    list(APPEND bad "${rel}")
  endforeach()
  list(REMOVE_DUPLICATES bad)
  list(JOIN bad "\n  " text)
  message(FATAL_ERROR "format: not formatted as .clang-format says (run clang-format -i):\n  ${text}")
endif()
message(STATUS "format: ${n} files formatted")
