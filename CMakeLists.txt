cmake_minimum_required(VERSION 3.20)
project(debris VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

option(DEBRIS_BUILD_TESTS "Build the tests" ON)
option(DEBRIS_BUILD_BENCH "Build the benchmarks" ON)

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(SQLite3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(OpenSSL REQUIRED)
find_program(GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)

# Warnings on our own targets only.
set(DEBRIS_WARNINGS -Wall -Wextra -Werror)

# --- generated API code -------------------------------------------------------------
set(PROTO_DIR ${CMAKE_CURRENT_SOURCE_DIR}/proto)
set(GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${GEN_DIR})
set(PROTO_FILES debris/v1/scenario.proto debris/v1/service.proto)
set(PROTO_SRCS)
foreach(p ${PROTO_FILES})
  string(REGEX REPLACE "\\.proto$" "" stem ${p})
  set(outs ${GEN_DIR}/${stem}.pb.cc ${GEN_DIR}/${stem}.pb.h
           ${GEN_DIR}/${stem}.grpc.pb.cc ${GEN_DIR}/${stem}.grpc.pb.h)
  add_custom_command(
    OUTPUT ${outs}
    COMMAND protobuf::protoc --proto_path=${PROTO_DIR} --cpp_out=${GEN_DIR}
            --grpc_out=${GEN_DIR} --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN} ${p}
    DEPENDS ${PROTO_DIR}/${p}
    COMMENT "protoc ${p}")
  list(APPEND PROTO_SRCS ${GEN_DIR}/${stem}.pb.cc ${GEN_DIR}/${stem}.grpc.pb.cc)
endforeach()
add_library(debris_proto STATIC ${PROTO_SRCS})
target_include_directories(debris_proto PUBLIC ${GEN_DIR})
target_link_libraries(debris_proto PUBLIC protobuf::libprotobuf gRPC::grpc++ gRPC::grpc++_reflection)
set_target_properties(debris_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)

# --- libdebris: the engine ----------------------------------------------------------
file(GLOB_RECURSE DEBRIS_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(debris STATIC ${DEBRIS_SRCS})
target_include_directories(debris PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${HDF5_INCLUDE_DIRS})
target_compile_definitions(debris PUBLIC DEBRIS_VERSION="${PROJECT_VERSION}")
target_compile_options(debris PRIVATE ${DEBRIS_WARNINGS})
target_link_libraries(debris PUBLIC debris_proto Eigen3::Eigen OpenMP::OpenMP_CXX
                                    ${HDF5_C_LIBRARIES} Threads::Threads)

# The particle (SPH and DEM) pair loops are the hot loops of the product: full optimisation for the
# machine that builds (and runs) them.
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-march=native DEBRIS_HAVE_MARCH_NATIVE)
set(DEBRIS_HOT_FLAGS -O3 -fno-math-errno)
if(DEBRIS_HAVE_MARCH_NATIVE)
  list(APPEND DEBRIS_HOT_FLAGS -march=native)
endif()
file(GLOB DEBRIS_SPH_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/sph/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/dem/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/coupling/*.cpp)
set_source_files_properties(${DEBRIS_SPH_SRCS} PROPERTIES COMPILE_OPTIONS "${DEBRIS_HOT_FLAGS}")
# The depth-integrated solvers (SMPM and finite volume alike, so that their cost comparison is
# fair): -O3, which unrolls the SMPM's 9 x 9 derivative products, but not -march=native: Eigen
# matrices of their classes are also freed by inline destructors in files built without it,
# and with AVX Eigen allocates them differently (measured: heap corruption in the tests).
file(GLOB DEBRIS_SHALLOW_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/shallow/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/shallow/smpm/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/shallow/fv/*.cpp)
set_source_files_properties(${DEBRIS_SHALLOW_SRCS} PROPERTIES COMPILE_OPTIONS "-O3;-fno-math-errno")

# --- the daemon, the client library and the CLI --------------------------------------
file(GLOB SERVER_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/server/*.cpp)
list(REMOVE_ITEM SERVER_SRCS ${CMAKE_CURRENT_SOURCE_DIR}/server/main.cpp)
add_library(debris_server STATIC ${SERVER_SRCS})
target_include_directories(debris_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/server)
target_compile_options(debris_server PRIVATE ${DEBRIS_WARNINGS})
target_link_libraries(debris_server PUBLIC debris SQLite::SQLite3 spdlog::spdlog OpenSSL::Crypto)
add_executable(debrisd server/main.cpp)
target_compile_options(debrisd PRIVATE ${DEBRIS_WARNINGS})
target_link_libraries(debrisd PRIVATE debris_server CLI11::CLI11)

add_library(debris_client STATIC client/client.cpp client/progress_bar.cpp)
target_include_directories(debris_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/client)
target_compile_options(debris_client PRIVATE ${DEBRIS_WARNINGS})
target_link_libraries(debris_client PUBLIC debris)
add_executable(debris_cli client/main.cpp)
set_target_properties(debris_cli PROPERTIES OUTPUT_NAME debris)
target_compile_options(debris_cli PRIVATE ${DEBRIS_WARNINGS})
target_link_libraries(debris_cli PRIVATE debris_client CLI11::CLI11)

if(DEBRIS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DEBRIS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
