# A program built against an installed texsal (docs/library.md):
#   cmake --install build --prefix /tmp/texsal-prefix
#   cmake -S examples/cpp -B /tmp/example -DCMAKE_PREFIX_PATH=/tmp/texsal-prefix
#   cmake --build /tmp/example && /tmp/example/saliency_summary data/samples/spot/spot_textured.obj
cmake_minimum_required(VERSION 3.18)
project(texsal_example LANGUAGES CXX)
find_package(texsal 0.1 CONFIG REQUIRED)
add_executable(saliency_summary saliency_summary.cpp)
target_link_libraries(saliency_summary PRIVATE texsal::saliency)
