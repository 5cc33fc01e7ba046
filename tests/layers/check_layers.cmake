# The layer rules of DESIGN.md, checked on every #include "..." of the project's C++ files:
#   sim/      includes nothing from methods/ or bench/;
#   methods/  includes only bench/metrics/ of bench/ (pure functions, which PP-Opt rewards reuse);
#   bench/cli/ is included by nothing outside bench/cli/.
# Run as `cmake -DROOT=<tree> -P check_layers.cmake`; every violation is printed as
# FILE:LINE: the include and the rule, and the script fails when there is one.
if(NOT ROOT)
  message(FATAL_ERROR "check_layers.cmake: pass -DROOT=<source tree>")
endif()
file(GLOB_RECURSE sources RELATIVE ${ROOT}
     ${ROOT}/sim/*.h ${ROOT}/sim/*.cpp ${ROOT}/methods/*.h ${ROOT}/methods/*.cpp
     ${ROOT}/bench/*.h ${ROOT}/bench/*.cpp ${ROOT}/tests/*.h ${ROOT}/tests/*.cpp)
set(violations 0)
foreach(source IN LISTS sources)
  if(source MATCHES "^tests/data/")  # fixtures, e.g. this check's own bad tree
    continue()
  endif()
  file(STRINGS ${ROOT}/${source} lines)
  set(number 0)
  foreach(line IN LISTS lines)
    math(EXPR number "${number} + 1")
    if(NOT line MATCHES "^[ \t]*#[ \t]*include[ \t]*\"([^\"]+)\"")
      continue()
    endif()
    set(included ${CMAKE_MATCH_1})
    set(rule "")
    if(source MATCHES "^sim/" AND included MATCHES "^(methods|bench)/")
      set(rule "sim/ includes nothing from methods/ or bench/")
    elseif(source MATCHES "^methods/" AND included MATCHES "^bench/" AND NOT included MATCHES "^bench/metrics/")
      set(rule "methods/ includes only bench/metrics/ of bench/")
    elseif(NOT source MATCHES "^bench/cli/" AND included MATCHES "^bench/cli/")
      set(rule "nothing outside bench/cli/ includes bench/cli/")
    endif()
    if(rule)
      message("${source}:${number}: #include \"${included}\": ${rule}")
      math(EXPR violations "${violations} + 1")
    endif()
  endforeach()
endforeach()
list(LENGTH sources count)
if(violations GREATER 0)
  message(FATAL_ERROR "${violations} include(s) break the layer rules (${count} files checked)")
endif()
message("layer rules hold: ${count} files checked")
