# A separate project that uses the installed hqp through find_package().
cmake_minimum_required(VERSION 3.22)
project(hqp_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(hqp 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE hqp::formulations hqp::backends hqp::io)
