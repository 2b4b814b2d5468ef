# libFuzzer targets for the mesh readers (clang only): scripts/fuzz builds and runs them.
foreach(name obj gltf)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE texsal::mesh)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
# The library itself is instrumented for coverage and sanitizers too.
target_compile_options(texsal_mesh PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
