# Header-only helpers any module may use (no Embree, no torch): one INTERFACE target. It also
# carries the generated texsal/version.h (the root CMakeLists.txt writes it).
add_library(texsal_util INTERFACE)
add_library(texsal::util ALIAS texsal_util)
set_target_properties(texsal_util PROPERTIES EXPORT_NAME util)
target_include_directories(texsal_util INTERFACE "$<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>"
                                                 "$<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>"
                                                 "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>")
target_link_libraries(texsal_util INTERFACE Threads::Threads)
texsal_install_module(util "")
