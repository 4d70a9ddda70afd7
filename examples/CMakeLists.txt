# Examples built against an installed ulna: cmake -S examples -B build-ex -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.22)
project(ulna_examples LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(ulna 0.1 REQUIRED)
add_executable(ik_minimal ik_minimal/main.cpp)
target_link_libraries(ik_minimal PRIVATE ulna::ulna)
