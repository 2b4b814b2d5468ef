# libFuzzer targets for the mesh readers and the checkpoint reader (clang only): scripts/fuzz
# builds and runs them.
foreach(name obj gltf)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE texsal::mesh)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
# The checkpoint reader does not include LibTorch: its source is compiled into the target (and
# instrumented with it), so the fuzzer needs neither LibTorch nor the nn module.
set(_torch_archive "${PROJECT_SOURCE_DIR}/src/texsal/nn/torch_archive.cpp")
add_executable(fuzz_checkpoint fuzz_checkpoint.cpp "${_torch_archive}")
target_link_libraries(fuzz_checkpoint PRIVATE texsal::mesh)
target_compile_options(fuzz_checkpoint PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(fuzz_checkpoint PRIVATE -fsanitize=fuzzer,address,undefined)
# The library itself is instrumented for coverage and sanitizers too.
target_compile_options(texsal_mesh PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
# Regenerates fuzz/seeds/checkpoint with texsal's writer (make_checkpoint_seeds <folder>); plain,
# not instrumented.
add_executable(make_checkpoint_seeds make_checkpoint_seeds.cpp "${_torch_archive}"
  "${PROJECT_SOURCE_DIR}/src/texsal/mesh/atomic_file.cpp")
target_include_directories(make_checkpoint_seeds PRIVATE "${PROJECT_SOURCE_DIR}/src")
