include(GoogleTest)
add_library(texsal_test_support STATIC support/test_helpers.cpp)
target_include_directories(texsal_test_support PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
# The test corpus is tests/data (MANIFEST.txt lists every file); the conformance vectors' .npy
# inputs are stored gzip-compressed and read through zlib.
find_package(ZLIB REQUIRED)
target_link_libraries(texsal_test_support PUBLIC texsal::mesh GTest::gtest PRIVATE ZLIB::ZLIB)
target_compile_definitions(texsal_test_support PUBLIC
  TEXSAL_CORPUS_DIR="${PROJECT_SOURCE_DIR}/tests/data"
  TEXSAL_BINARY="$<TARGET_FILE:texsal>"
  TEXSAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(texsal_test_support texsal)

foreach(module ${TEXSAL_BUILT_MODULES})
  texsal_add_test_suite(${module} DEPS texsal::${module} nlohmann_json::nlohmann_json)
endforeach()
set(_all_modules)
foreach(module ${TEXSAL_BUILT_MODULES})
  list(APPEND _all_modules texsal::${module})
endforeach()
texsal_add_test_suite(cli DEPS ${_all_modules} nlohmann_json::nlohmann_json)
# The test corpus itself (tests/data/MANIFEST.txt, THIRD_PARTY.md credits).
texsal_add_test_suite(corpus DEPS texsal::mesh)
