# The installed components of the umwelt package besides the runtime (umwelt::umwelt):
# each is a shared library, so its third-party dependencies (protobuf/ONNX, GDAL,
# OpenVDB, OpenCV, nlohmann_json) stay private to it and a consumer needs none of them.
#
#   umwelt_component(<target> <name>)
#
# makes <target> the component umwelt::<name> (libumwelt_<name>.so): versioned like the
# runtime, symbols hidden unless marked UMWELT_API (umwelt/export.hpp), public headers in
# the folder's include/ (include/umwelt/<name>/*.hpp), installed with them into the
# umweltTargets export set.
function(umwelt_component target name)
  add_library(umwelt::${name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES
    EXPORT_NAME ${name}
    OUTPUT_NAME umwelt_${name}
    VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
    # A component finds the components it needs beside it when installed (a RUNPATH is not
    # inherited: the `umwelt` command's own reaches only the libraries it links directly).
    INSTALL_RPATH "$ORIGIN")
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  install(TARGETS ${target} EXPORT umweltTargets
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/umwelt DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
          FILES_MATCHING PATTERN "*.hpp")
  set_property(GLOBAL APPEND PROPERTY UMWELT_COMPONENTS ${name})
endfunction()
