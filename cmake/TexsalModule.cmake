# texsal_add_module(<name> DEPS <targets...> [PRIVATE_DEPS <targets...>] [PRIVATE_HEADERS <h...>])
# One library target per module folder, named texsal_<name> with alias texsal::<name>.
# Sources are the folder's *.cpp; headers sit beside them and are included as <texsal/<name>/x.h>.
# `cmake --install` puts the library and the folder's public headers (all but PRIVATE_HEADERS)
# under the prefix and exports the target as texsal::<name> (texsalTargets, cmake/texsalConfig.cmake.in).
function(texsal_add_module name)
  cmake_parse_arguments(ARG "" "" "DEPS;PRIVATE_DEPS;PRIVATE_HEADERS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
  add_library(texsal_${name} ${sources})
  add_library(texsal::${name} ALIAS texsal_${name})
  set_target_properties(texsal_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(texsal_${name} PUBLIC "$<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>"
                                                   "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>")
  target_link_libraries(texsal_${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  texsal_warnings(texsal_${name})
  texsal_install_module(${name} "${ARG_PRIVATE_HEADERS}")
endfunction()

# Installs texsal_<name> into the export set and its public headers to include/texsal/<name>/.
function(texsal_install_module name private_headers)
  install(TARGETS texsal_${name} EXPORT texsalTargets
          ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}"
          LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}")
  file(GLOB headers "${CMAKE_CURRENT_SOURCE_DIR}/*.h")
  foreach(h ${private_headers})
    list(REMOVE_ITEM headers "${CMAKE_CURRENT_SOURCE_DIR}/${h}")
  endforeach()
  install(FILES ${headers} DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/texsal/${name}")
  set_property(GLOBAL APPEND PROPERTY TEXSAL_INSTALLED_MODULES ${name})
endfunction()

function(texsal_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wshadow -Wno-unused-parameter)
endfunction()

# Sweeps over the whole corpus with a predictor or the CLI (seconds each, minutes under ASan; the
# readers they exercise are fuzzed and tested mesh by mesh elsewhere). A gtest filter.
set(TEXSAL_SLOW_TESTS
    "ClassicalSaliency.EverySharedMesh*:PredictClassicalCli.NoOptions*:CliInfo.EverySharedMesh*:Models/ModelTraining.*:Train.StagesAndAblationsTrainAndPredict:ModelRegistry.PredictWithAReferenceStateDictGivesTheReferenceOutputs:Render.EveryCorpusMeshInEveryModeIsCentredAndFramed")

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
