# An out-of-tree program that uses the installed holefill package, as a user
# would: find_package(holefill) and holefill::holefill.
cmake_minimum_required(VERSION 3.25)
project(holefill_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(holefill 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE holefill::holefill)
