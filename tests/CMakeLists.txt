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

# The web viewer in a real browser (web/test/, label "browser"): Debian's chromium driven by
# playwright-core from web/node_modules, opening the page that `texsal view` writes for spot.
if(TEXSAL_HAVE_VIEWER)
  find_program(TEXSAL_NODE node)
  find_program(TEXSAL_CHROMIUM NAMES chromium chromium-browser)
  if(TEXSAL_NODE AND TEXSAL_CHROMIUM AND EXISTS "${PROJECT_SOURCE_DIR}/web/node_modules/playwright-core")
    add_test(NAME Viewer.Browser
             COMMAND "${TEXSAL_NODE}" --test --test-concurrency=1 --test-reporter=spec
                     "${PROJECT_SOURCE_DIR}/web/test/viewer.test.mjs")
    set_tests_properties(Viewer.Browser PROPERTIES
      LABELS browser TIMEOUT 600
      ENVIRONMENT "TEXSAL_BIN=$<TARGET_FILE:texsal>;TEXSAL_MESH=${PROJECT_SOURCE_DIR}/data/samples/spot/spot_textured.obj;TEXSAL_CHROMIUM=${TEXSAL_CHROMIUM}")
  elseif(TEXSAL_REQUIRE_VIEWER)
    message(FATAL_ERROR "the browser tests need node, chromium and web/node_modules/playwright-core: "
                        "run scripts/setup, which installs them")
  else()
    message(WARNING "no node, chromium or playwright-core: the browser tests are not built")
  endif()
endif()

# texsal as an installed package (label "package"): cmake --install into a temporary prefix, and
# examples/cpp built against it through find_package(texsal) and through pkg-config.
add_test(NAME Package.InstallAndBuildTheExample
         COMMAND "${PROJECT_SOURCE_DIR}/tests/package/install_test.sh" "${PROJECT_BINARY_DIR}"
                 "${PROJECT_SOURCE_DIR}")
set_tests_properties(Package.InstallAndBuildTheExample PROPERTIES LABELS package TIMEOUT 600)
