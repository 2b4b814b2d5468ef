find_package(benchmark QUIET)
file(GLOB bench_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp")
# Benches of modules that are not built (no LibTorch, skipped modules) are left out.
set(_bench_modules "network:nn" "train:nn" "models:nn" "learning:nn" "gaze:gaze" "simplify:simplify" "geometry:geometry"
    "render:render" "viewer:render")
foreach(pair ${_bench_modules})
  string(REPLACE ":" ";" pair "${pair}")
  list(GET pair 0 bench)
  list(GET pair 1 module)
  if(NOT module IN_LIST TEXSAL_BUILT_MODULES)
    list(REMOVE_ITEM bench_sources "${CMAKE_CURRENT_SOURCE_DIR}/${bench}_bench.cpp")
  endif()
endforeach()
# geometry_bench is a Google Benchmark program (libbenchmark-dev); left out without it.
if(NOT TARGET benchmark::benchmark)
  list(REMOVE_ITEM bench_sources "${CMAKE_CURRENT_SOURCE_DIR}/geometry_bench.cpp")
endif()
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  foreach(module ${TEXSAL_BUILT_MODULES})
    target_link_libraries(${name} PRIVATE texsal::${module})
  endforeach()
  # tests/support holds the generated meshes tests and benches share (lat_long_sphere.h).
  target_include_directories(${name} PRIVATE "${PROJECT_SOURCE_DIR}/tests")
  target_compile_definitions(${name} PRIVATE TEXSAL_CORPUS_DIR="${PROJECT_SOURCE_DIR}/tests/data"
                                             TEXSAL_BINARY_PATH="$<TARGET_FILE:texsal>"
                                             TEXSAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  texsal_warnings(${name})
endforeach()

# The network bench measures inference as the texsal binary runs it: with tcmalloc (docs/design.md).
foreach(torch_bench network_bench train_bench models_bench learning_bench)
  if(TARGET ${torch_bench} AND TEXSAL_TCMALLOC)
    target_link_libraries(${torch_bench} PRIVATE "${TEXSAL_TCMALLOC}")
  endif()
endforeach()

if(TARGET geometry_bench)
  target_link_libraries(geometry_bench PRIVATE benchmark::benchmark)
endif()

# Peers measured beside texsal (bench only, never a dependency of the library).
find_package(meshoptimizer QUIET)
if(TARGET simplify_bench AND TARGET meshoptimizer::meshoptimizer)
  target_link_libraries(simplify_bench PRIVATE meshoptimizer::meshoptimizer)
  target_compile_definitions(simplify_bench PRIVATE TEXSAL_HAVE_MESHOPTIMIZER=1)
endif()
