# Checks what a shared library of umwelt exports (nm -D): symbols are hidden
# unless marked UMWELT_API, so no internal namespace may show up except the
# test-only internals named in ALLOW, and the symbols in REQUIRE must.
#
#   cmake -DNM=nm -DLIB=libumwelt.so "-DINTERNAL=regex" ["-DALLOW=regex"] "-DREQUIRE=name,name" -P check_exports.cmake
foreach(v NM LIB INTERNAL REQUIRE)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "check_exports.cmake: -D${v}=... is missing")
  endif()
endforeach()
execute_process(COMMAND ${NM} -D -C --defined-only ${LIB} OUTPUT_VARIABLE out RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${NM} failed on ${LIB}")
endif()
string(REPLACE "\n" ";" lines "${out}")
set(ours 0)
set(leaked "")
foreach(line IN LISTS lines)
  # "<address> <type> <name>"; type info and vtables name the class after "for ".
  if(NOT line MATCHES "^[0-9a-f]+ [A-Za-z] (.*)$")
    continue()
  endif()
  string(REGEX REPLACE "^(typeinfo name for |typeinfo for |vtable for |VTT for |guard variable for )" "" name
         "${CMAKE_MATCH_1}")
  # clang's ifunc resolvers of target_clones functions are global whatever the
  # function's linkage: compiler-made, not part of the interface.
  # clang also exports std::get-like instantiations over a public class's private
  # member type; they demangle as "<return type> (<arguments>)", with no name.
  if(NOT name MATCHES "^umwelt::" OR name MATCHES " \\(\\.resolver\\)$" OR name MATCHES "^[^(]*[*&] \\(")
    continue()
  endif()
  math(EXPR ours "${ours} + 1")
  if(name MATCHES "${INTERNAL}" AND NOT (DEFINED ALLOW AND name MATCHES "${ALLOW}"))
    list(APPEND leaked "${name}")
  endif()
endforeach()
string(REPLACE "," ";" REQUIRE "${REQUIRE}")
foreach(want IN LISTS REQUIRE)
  string(FIND "${out}" "${want}" at)
  if(at LESS 0)
    message(FATAL_ERROR "${LIB} does not export ${want}")
  endif()
endforeach()
list(LENGTH leaked n)
if(n GREATER 0)
  list(JOIN leaked "\n  " text)
  message(FATAL_ERROR "${LIB} exports ${n} internal symbols:\n  ${text}")
endif()
message(STATUS "${LIB}: ${ours} umwelt symbols exported, none internal")
