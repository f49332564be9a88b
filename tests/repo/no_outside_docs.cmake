# No file of the project names a document outside the repository: the design notes, the contract
# and the style guide the project started from live beside it, not in it, and its users do not
# have them. The project's own documents are in docs/.
#
# Usage: cmake -DROOT=<repository root> -P tests/repo/no_outside_docs.cmake
# Searches the files git tracks (git grep, text files only); without git (an exported tree) every
# file under the project's folders. Fails listing file:line and the line of every hit.
cmake_minimum_required(VERSION 3.25)

if(NOT DEFINED ROOT OR NOT IS_DIRECTORY "${ROOT}")
  message(FATAL_ERROR "no_outside_docs: pass the repository root as -DROOT=<dir>")
endif()

# This file names the patterns itself, so it is the one file left out.
set(self "tests/repo/no_outside_docs.cmake")
set(patterns "DESIGN.md" "CONTRACT.md" "STYLE.md" "../shared")

set(hits "")
set(searched FALSE)
find_program(GIT_EXECUTABLE git)
if(GIT_EXECUTABLE)
  execute_process(COMMAND "${GIT_EXECUTABLE}" -C "${ROOT}" rev-parse --is-inside-work-tree
                  RESULT_VARIABLE in_tree OUTPUT_QUIET ERROR_QUIET)
  if(in_tree EQUAL 0)
    set(args "")
    foreach(p IN LISTS patterns)
      list(APPEND args -e "${p}")
    endforeach()
    # -I: skip binary files; -F: fixed strings; -n: line numbers; tracked files of the work tree.
    execute_process(
      COMMAND "${GIT_EXECUTABLE}" -C "${ROOT}" grep -n -I -F ${args} -- . ":(exclude)${self}"
      RESULT_VARIABLE rc
      OUTPUT_VARIABLE out
      ERROR_VARIABLE err)
    if(rc EQUAL 0)
      set(hits "${out}")
      set(searched TRUE)
    elseif(rc EQUAL 1)
      set(searched TRUE)  # no match
    else()
      message(WARNING "no_outside_docs: git grep failed (${rc}: ${err}); searching the folders")
    endif()
  endif()
endif()

if(NOT searched)
  file(GLOB_RECURSE files LIST_DIRECTORIES FALSE RELATIVE "${ROOT}"
       "${ROOT}/src/*" "${ROOT}/include/*" "${ROOT}/tests/*" "${ROOT}/tools/*" "${ROOT}/jobs/*"
       "${ROOT}/schemas/*" "${ROOT}/docs/*" "${ROOT}/.ci/*")
  list(APPEND files README.md CMakeLists.txt .clang-format .clang-tidy .gitignore)
  foreach(f IN LISTS files)
    if(f STREQUAL self OR NOT EXISTS "${ROOT}/${f}" OR f MATCHES "(^|/)__pycache__/")
      continue()
    endif()
    # file(STRINGS) reads text out of any file, binary ones included; it gives no line numbers.
    file(STRINGS "${ROOT}/${f}" lines ENCODING UTF-8
         REGEX "DESIGN\\.md|CONTRACT\\.md|STYLE\\.md|\\.\\./shared")
    foreach(l IN LISTS lines)
      string(APPEND hits "${f}: ${l}\n")
    endforeach()
  endforeach()
endif()

if(NOT hits STREQUAL "")
  string(REGEX MATCHALL "\n" n "${hits}")
  list(LENGTH n count)
  message(NOTICE "${hits}")
  message(FATAL_ERROR
          "no_outside_docs: the ${count} line(s) above name a document outside the repository "
          "(DESIGN.md, CONTRACT.md, STYLE.md or ../shared); point to docs/ instead")
endif()
message(STATUS "no_outside_docs: no file names a document outside the repository")
