cmake_minimum_required(VERSION 3.18)
project(texsal VERSION 0.1.0 LANGUAGES CXX C)

# Release by default: the geometry and network code is 10-50x slower without optimisation.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(TEXSAL_BUILD_TESTS "Build the GoogleTest suites (tests/)" ON)
option(TEXSAL_BUILD_BENCH "Build the benchmarks (bench/)" ON)
option(TEXSAL_BUILD_FUZZ "Build the libFuzzer targets (fuzz/, needs clang)" OFF)
option(TEXSAL_WITH_TORCH "Build the LibTorch network module (src/texsal/nn)" ON)
option(TEXSAL_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(TEXSAL_REQUIRE_VIEWER
       "Fail when web/node_modules lacks the web viewer's packages (scripts/setup sets it)" OFF)
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(TexsalModule)

if(TEXSAL_SANITIZE)
  # -O1 (after the build type's -O3): it halves the compile time of the LibTorch files under the
  # sanitizers (measured: 161 s -> 85 s CPU for nn/trainer.cpp), and the tests' time is spent in
  # the prebuilt LibTorch anyway.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -O1)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(tinyobjloader REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
if(TEXSAL_WITH_TORCH)
  # At the top level: its imported targets must be visible to the CLI, tests and benches too.
  find_package(Torch REQUIRED)
endif()
set(TEXSAL_SKIP_MODULES "" CACHE STRING "Module folders not to build (a developer's partial build)")

# Module graph (docs/design.md): mesh <- texture <- raycast <- gaze / saliency / simplify <- nn <- cli,
# with the header-only util (a thread helper) below them all.
# Every module folder with a CMakeLists.txt is built (nn only with TEXSAL_WITH_TORCH).
set(TEXSAL_MODULES util mesh geometry texture raycast gaze saliency simplify render)
set(TEXSAL_BUILT_MODULES)
foreach(module ${TEXSAL_MODULES})
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/src/texsal/${module}/CMakeLists.txt" AND
     NOT module IN_LIST TEXSAL_SKIP_MODULES)
    add_subdirectory(src/texsal/${module})
    list(APPEND TEXSAL_BUILT_MODULES ${module})
  endif()
endforeach()
if(TEXSAL_WITH_TORCH)
  add_subdirectory(src/texsal/nn)
  list(APPEND TEXSAL_BUILT_MODULES nn)
endif()
add_subdirectory(src/cli)
include(TexsalPackage)

if(TEXSAL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(TEXSAL_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(TEXSAL_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
