# A project outside volsample that uses its installed CMake package, as a
# user's would (run by tests/package_consumer/run.cmake).
cmake_minimum_required(VERSION 3.20)
project(volsample_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(volsample 0.1 CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE volsample::volsample)
