file(GLOB cli_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
# Commands of skipped modules (TEXSAL_SKIP_MODULES) are left out.
set(_cli_command_modules "gaze:gaze" "simulate:gaze" "simplify:simplify" "simplify:render" "render:render"
                          "view:render" "view:gaze" "gaze:render")
foreach(pair ${_cli_command_modules})
  string(REPLACE ":" ";" pair "${pair}")
  list(GET pair 0 command)
  list(GET pair 1 module)
  if(module IN_LIST TEXSAL_SKIP_MODULES)
    list(REMOVE_ITEM cli_sources "${CMAKE_CURRENT_SOURCE_DIR}/${command}.cpp")
  endif()
endforeach()

# Two executables from one set of sources. `texsal` does not link LibTorch, whose start-up
# (operator registration before main) costs about 0.4 s per process; the network commands
# (predict --weights, train) replace it by `texsal-nn` beside it, which has every command.
# The files that differ between the two (TEXSAL_WITH_TORCH) are compiled once for each.
set(_cli_per_binary main.cpp predict.cpp train.cpp)
set(_cli_common ${cli_sources})
foreach(f ${_cli_per_binary})
  list(REMOVE_ITEM _cli_common "${CMAKE_CURRENT_SOURCE_DIR}/${f}")
endforeach()
list(TRANSFORM _cli_per_binary PREPEND "${CMAKE_CURRENT_SOURCE_DIR}/")

set(_cli_modules ${TEXSAL_BUILT_MODULES})
list(REMOVE_ITEM _cli_modules nn)
add_library(texsal_cli_common OBJECT ${_cli_common})
target_link_libraries(texsal_cli_common PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(texsal_cli_common PRIVATE TEXSAL_VERSION="${PROJECT_VERSION}")
foreach(module ${_cli_modules})
  target_link_libraries(texsal_cli_common PRIVATE texsal::${module})
endforeach()
texsal_warnings(texsal_cli_common)

# glibc malloc costs 5-10x in page faults on LibTorch's large tensors (docs/design.md): link
# tcmalloc in a LibTorch build, but not in the sanitizer build: ASan brings its own allocator.
if(TEXSAL_WITH_TORCH AND NOT TEXSAL_SANITIZE)
  find_library(TEXSAL_TCMALLOC NAMES tcmalloc_minimal libtcmalloc_minimal.so.4)
  if(NOT TEXSAL_TCMALLOC)
    message(WARNING "tcmalloc not found (Debian libtcmalloc-minimal4): inference will be slower")
  endif()
endif()

function(texsal_cli_executable name with_torch)
  add_executable(${name} ${_cli_per_binary} $<TARGET_OBJECTS:texsal_cli_common>)
  # `texsal --version` prints the project() version (CHANGELOG.md's newest release).
  target_compile_definitions(${name} PRIVATE TEXSAL_VERSION="${PROJECT_VERSION}")
  target_link_libraries(${name} PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json)
  foreach(module ${_cli_modules})
    target_link_libraries(${name} PRIVATE texsal::${module})
  endforeach()
  if(with_torch)
    target_link_libraries(${name} PRIVATE texsal::nn)
    target_compile_definitions(${name} PRIVATE TEXSAL_WITH_TORCH=1)
  elseif(TEXSAL_WITH_TORCH)
    target_compile_definitions(${name} PRIVATE TEXSAL_NN_EXECUTABLE="texsal-nn")
  endif()
  if(TEXSAL_WITH_TORCH AND TEXSAL_TCMALLOC)
    target_link_libraries(${name} PRIVATE "${TEXSAL_TCMALLOC}")
  endif()
  texsal_warnings(${name})
  # build/texsal and build/texsal-nn, where the README and scripts expect them.
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}")
  install(TARGETS ${name} RUNTIME DESTINATION bin)
endfunction()

texsal_cli_executable(texsal OFF)
if(TEXSAL_WITH_TORCH)
  texsal_cli_executable(texsal-nn ON)
  add_dependencies(texsal texsal-nn)
endif()
