# A project that uses an installed umwelt: find_package + one target.
cmake_minimum_required(VERSION 3.25)
project(umwelt_consumer LANGUAGES CXX)
find_package(umwelt 0.1 REQUIRED)
add_executable(umwelt_consumer main.cpp)
target_link_libraries(umwelt_consumer PRIVATE umwelt::umwelt)
