include(GoogleTest)
add_library(texsal_test_support STATIC support/test_helpers.cpp)
target_include_directories(texsal_test_support PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(texsal_test_support PUBLIC texsal::mesh GTest::gtest)
target_compile_definitions(texsal_test_support PUBLIC
  TEXSAL_SHARED_DATA_DEFAULT="${TEXSAL_SHARED_DATA}"
  TEXSAL_BINARY="$<TARGET_FILE:texsal>"
  TEXSAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(texsal_test_support texsal)

texsal_add_test_suite(mesh DEPS texsal::mesh)
texsal_add_test_suite(texture DEPS texsal::texture)
texsal_add_test_suite(saliency DEPS texsal::saliency)
texsal_add_test_suite(cli DEPS texsal::mesh texsal::saliency nlohmann_json::nlohmann_json)
