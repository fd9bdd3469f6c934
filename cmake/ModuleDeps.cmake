# splash_check_module_deps(<target> ALLOWED <splash libraries...>): stops the configure step when
# <target> links a splash library that is not in ALLOWED (publicly or privately), or when one of
# the library files of the calling folder (its .h and .cc, without *_test*, *_benchmark* and
# *_validation* files: test code may use more) includes a header of another module that is not
# in ALLOWED. So a module's dependencies are the ones its CMakeLists.txt states (ARCHITECTURE.md:
# tracking/, synth/, sim/ and compare/ depend on core/ only). Call it in the module's
# CMakeLists.txt after every target_link_libraries of <target>. Third-party libraries are not
# checked. The includes are read when CMake configures (a fresh CI build always does).
function(splash_check_module_deps target)
  cmake_parse_arguments(ARG "" "" "ALLOWED" ${ARGN})
  foreach(property LINK_LIBRARIES INTERFACE_LINK_LIBRARIES)
    get_target_property(libs ${target} ${property})
    if(NOT libs)
      continue()
    endif()
    foreach(lib ${libs})
      # Private dependencies of a static library show up as $<LINK_ONLY:lib>.
      string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" lib "${lib}")
      if(lib MATCHES "^splash_" AND NOT lib IN_LIST ARG_ALLOWED)
        message(FATAL_ERROR "splash: ${target} links ${lib}; it may link only ${ARG_ALLOWED} "
                            "(the module dependency rule, ARCHITECTURE.md)")
      endif()
    endforeach()
  endforeach()

  get_filename_component(own ${CMAKE_CURRENT_SOURCE_DIR} NAME)
  set(allowed_dirs ${own})
  foreach(lib ${ARG_ALLOWED})
    string(REGEX REPLACE "^splash_" "" dir ${lib})
    list(APPEND allowed_dirs ${dir})
  endforeach()
  string(JOIN ", " allowed_text ${allowed_dirs})
  file(GLOB files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.h ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
  foreach(file ${files})
    get_filename_component(name ${file} NAME)
    if(name MATCHES "_test|_benchmark|_validation")
      continue()
    endif()
    file(STRINGS ${file} includes REGEX "^#include \"[a-z_]+/")
    foreach(line ${includes})
      string(REGEX REPLACE "^#include \"([a-z_]+)/.*" "\\1" dir "${line}")
      if(NOT dir IN_LIST allowed_dirs)
        message(FATAL_ERROR "splash: ${own}/${name} includes ${dir}/ (${line}); ${target} may use "
                            "only ${allowed_text} (the module dependency rule, ARCHITECTURE.md)")
      endif()
    endforeach()
  endforeach()
endfunction()
