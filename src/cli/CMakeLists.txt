file(GLOB cli_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
add_executable(texsal ${cli_sources})
target_link_libraries(texsal PRIVATE texsal::mesh texsal::texture texsal::saliency CLI11::CLI11
                                     nlohmann_json::nlohmann_json)
if(TEXSAL_WITH_TORCH)
  target_link_libraries(texsal PRIVATE texsal::nn)
  target_compile_definitions(texsal PRIVATE TEXSAL_WITH_TORCH=1)
endif()
texsal_warnings(texsal)
# build/texsal, where the README and scripts expect it.
set_target_properties(texsal PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}")
install(TARGETS texsal RUNTIME DESTINATION bin)
