# Header-only helpers any module may use (no Embree, no torch): one INTERFACE target.
add_library(texsal_util INTERFACE)
add_library(texsal::util ALIAS texsal_util)
target_include_directories(texsal_util INTERFACE "${PROJECT_SOURCE_DIR}/src")
target_link_libraries(texsal_util INTERFACE Threads::Threads)
