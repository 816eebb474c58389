# A C++ program against an installed ringflow: cmake -S examples -B build-example
#   -DCMAKE_PREFIX_PATH=<prefix of `cmake --install build --prefix ...`>
cmake_minimum_required(VERSION 3.22)
project(ringflow_example LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(ringflow REQUIRED)
add_executable(hydrostatic_in_memory hydrostatic_in_memory.cpp)
target_link_libraries(hydrostatic_in_memory PRIVATE ringflow::core)
