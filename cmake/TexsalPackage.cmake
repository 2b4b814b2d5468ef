# texsal as a C++ package (docs/library.md). `cmake --install build --prefix P` puts under P:
#   include/texsal/<module>/*.h   the public headers (texsal_add_module's PRIVATE_HEADERS stay out),
#   include/texsal/texsal.h       the umbrella header, include/texsal/version.h the version macros;
#   lib/libtexsal_<module>.a      the module libraries;
#   lib/cmake/texsal/             texsalConfig.cmake: find_package(texsal CONFIG REQUIRED) gives
#                                 texsal::<module> and texsal::texsal (all of them);
#   lib/pkgconfig/texsal.pc       the same for pkg-config;
#   bin/texsal, bin/texsal-nn     the programs.
include(CMakePackageConfigHelpers)

configure_file("${PROJECT_SOURCE_DIR}/cmake/version.h.in"
               "${PROJECT_BINARY_DIR}/include/texsal/version.h" @ONLY)
install(FILES "${PROJECT_BINARY_DIR}/include/texsal/version.h" "${PROJECT_SOURCE_DIR}/src/texsal/texsal.h"
        DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/texsal")

get_property(_texsal_installed GLOBAL PROPERTY TEXSAL_INSTALLED_MODULES)
add_library(texsal_all INTERFACE)
add_library(texsal::texsal ALIAS texsal_all)
set_target_properties(texsal_all PROPERTIES EXPORT_NAME texsal)
foreach(module ${_texsal_installed})
  target_link_libraries(texsal_all INTERFACE texsal_${module})
endforeach()
install(TARGETS texsal_all EXPORT texsalTargets)

install(EXPORT texsalTargets NAMESPACE texsal:: DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/texsal")
set(TEXSAL_PACKAGE_WITH_NN ${TEXSAL_WITH_TORCH})
configure_package_config_file("${PROJECT_SOURCE_DIR}/cmake/texsalConfig.cmake.in"
                              "${PROJECT_BINARY_DIR}/texsalConfig.cmake"
                              INSTALL_DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/texsal")
write_basic_package_version_file("${PROJECT_BINARY_DIR}/texsalConfigVersion.cmake"
                                 COMPATIBILITY SameMinorVersion)
install(FILES "${PROJECT_BINARY_DIR}/texsalConfig.cmake"
              "${PROJECT_BINARY_DIR}/texsalConfigVersion.cmake"
        DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/texsal")

# pkg-config: the torch-free modules, in link order, and their system libraries (texsal::nn needs
# LibTorch's own flags: use the CMake package for it).
set(_pc_libs "")
foreach(module render simplify saliency gaze raycast texture geometry mesh)
  if(module IN_LIST _texsal_installed)
    string(APPEND _pc_libs " -ltexsal_${module}")
  endif()
endforeach()
# The prefix relative to the .pc file's folder, so that `cmake --install --prefix P` needs no
# reconfigure ("lib/pkgconfig" -> "../..").
string(REGEX REPLACE "[^/]+" ".." _pc_up "${CMAKE_INSTALL_LIBDIR}/pkgconfig")
configure_file("${PROJECT_SOURCE_DIR}/cmake/texsal.pc.in" "${PROJECT_BINARY_DIR}/texsal.pc" @ONLY)
install(FILES "${PROJECT_BINARY_DIR}/texsal.pc" DESTINATION "${CMAKE_INSTALL_LIBDIR}/pkgconfig")
