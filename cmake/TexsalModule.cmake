# texsal_add_module(<name> DEPS <targets...>)
# One library target per module folder, named texsal_<name> with alias texsal::<name>.
# Sources are the folder's *.cpp; headers sit beside them and are included as <texsal/<name>/x.h>.
function(texsal_add_module name)
  cmake_parse_arguments(ARG "" "" "DEPS;PRIVATE_DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
  add_library(texsal_${name} ${sources})
  add_library(texsal::${name} ALIAS texsal_${name})
  target_include_directories(texsal_${name} PUBLIC "${PROJECT_SOURCE_DIR}/src")
  target_link_libraries(texsal_${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  texsal_warnings(texsal_${name})
endfunction()

function(texsal_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wshadow -Wno-unused-parameter)
endfunction()

# Sweeps over the whole corpus with a predictor or the CLI (seconds each, minutes under ASan; the
# readers they exercise are fuzzed and tested mesh by mesh elsewhere). A gtest filter.
set(TEXSAL_SLOW_TESTS
    "ClassicalSaliency.EverySharedMesh*:PredictClassicalCli.NoOptions*:CliInfo.EverySharedMesh*:Models/ModelTraining.*")

# texsal_add_test_suite(<module> DEPS <targets...>): one gtest binary per tests/<module>/ folder.
function(texsal_add_test_suite module)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cpp")
  if(NOT sources)
    return()
  endif()
  add_executable(test_${module} ${sources})
  target_link_libraries(test_${module} PRIVATE ${ARG_DEPS} texsal_test_support GTest::gtest_main)
  texsal_warnings(test_${module})
  # Tests matching TEXSAL_SLOW_TESTS get the ctest label "slow": CI runs them once, in the plain
  # build, and leaves them out under the sanitizers (ctest -LE slow).
  gtest_discover_tests(test_${module} DISCOVERY_TIMEOUT 60 TEST_FILTER "-${TEXSAL_SLOW_TESTS}")
  gtest_discover_tests(test_${module} DISCOVERY_TIMEOUT 60 TEST_FILTER "${TEXSAL_SLOW_TESTS}"
                       PROPERTIES LABELS slow)
endfunction()
