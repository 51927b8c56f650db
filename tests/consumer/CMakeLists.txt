cmake_minimum_required(VERSION 3.25)
project(pathmpc_consumer LANGUAGES CXX)

find_package(pathmpc CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE pathmpc::pathmpc)
