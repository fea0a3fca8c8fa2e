# An outside project that uses the installed trbvh C++ library:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<where trbvh was installed> && cmake --build build && ./build/trace_cube
cmake_minimum_required(VERSION 3.24)
project(trbvh_example LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(trbvh CONFIG REQUIRED)

add_executable(trace_cube trace_cube.cpp)
target_link_libraries(trace_cube PRIVATE trbvh::trbvh)
