# The C++ API's answers to bad input, built against the installed trbvh package (driven by tests/test_cpp_package.py).
cmake_minimum_required(VERSION 3.24)
project(trbvh_bad_input LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(trbvh CONFIG REQUIRED)

add_executable(bad_input bad_input.cpp)
target_link_libraries(bad_input PRIVATE trbvh::trbvh)
