# A separate project using the installed inference library, as a game engine would.
cmake_minimum_required(VERSION 3.20)
project(infer_consumer LANGUAGES CXX)
find_package(softdeca_infer 0.1 REQUIRED)
add_executable(infer_consumer main.cpp)
target_link_libraries(infer_consumer PRIVATE softdeca::infer)
